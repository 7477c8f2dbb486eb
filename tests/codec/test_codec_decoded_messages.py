"""Decoded messages behave like constructed ones, although the decoder fills only ``__dict__``.

The decoder leaves pydantic's ``__pydantic_fields_set__``, ``__pydantic_extra__`` and
``__pydantic_private__`` slots empty (``Message.__getattr__`` supplies them on first use);
everything pydantic does with a message must still work on a decoded one.
"""

from __future__ import annotations

import copy
import json
import pickle
from typing import Any

import numpy as np
import pytest

from aiorobo._errors import SealedMessageError
from aiorobo._message import SealedList
from aiorobo.codec import deserialize, serialize
from tests.codec.codec_helpers import message_class


def _pose_stamped() -> Any:
    c = message_class
    return c("geometry_msgs/msg/PoseStamped")(
        header=c("std_msgs/msg/Header")(
            stamp=c("builtin_interfaces/msg/Time")(sec=17, nanosec=42), frame_id="map"
        ),
        pose=c("geometry_msgs/msg/Pose")(
            position=c("geometry_msgs/msg/Point")(x=1.5, y=-2.0, z=3.25),
            orientation=c("geometry_msgs/msg/Quaternion")(x=0.0, y=0.0, z=0.6, w=0.8),
        ),
    )


def _cloud() -> Any:
    c = message_class
    field = c("sensor_msgs/msg/PointField")
    return c("sensor_msgs/msg/PointCloud2")(
        header=c("std_msgs/msg/Header")(frame_id="lidar"),
        height=1,
        width=2,
        fields=[field(name=n, offset=4 * i, datatype=7, count=1) for i, n in enumerate("xy")],
        point_step=8,
        row_step=16,
        data=np.arange(16, dtype=np.uint8),
        is_dense=True,
    )


@pytest.fixture(params=["pose", "cloud"])
def pair(request: pytest.FixtureRequest) -> tuple[Any, Any]:
    """(constructed message, the same decoded from its CDR bytes)."""
    built = _pose_stamped() if request.param == "pose" else _cloud()
    return built, deserialize(serialize(built), type(built))


def test_equal_both_ways_and_same_repr(pair: tuple[Any, Any]) -> None:
    built, decoded = pair
    assert decoded == built and built == decoded
    assert repr(decoded) == repr(built)


def test_fields_set_and_dumps(pair: tuple[Any, Any]) -> None:
    built, decoded = pair
    every = set(type(built).model_fields)
    assert decoded.model_fields_set == every
    assert decoded.header.model_fields_set == {"stamp", "frame_id"}
    assert decoded.model_extra is None
    dump = decoded.model_dump()
    assert dump == built.model_dump()
    assert decoded.model_dump(exclude_unset=True).keys() == every
    assert json.loads(decoded.model_dump_json()) == json.loads(built.model_dump_json())
    assert decoded.model_dump_json(exclude_unset=True) == decoded.model_dump_json()


def test_decoded_pose_values() -> None:
    decoded = deserialize(serialize(_pose_stamped()), type(_pose_stamped()))
    assert decoded.model_dump(exclude_unset=True) == {
        "header": {"stamp": {"sec": 17, "nanosec": 42}, "frame_id": "map"},
        "pose": {
            "position": {"x": 1.5, "y": -2.0, "z": 3.25},
            "orientation": {"x": 0.0, "y": 0.0, "z": 0.6, "w": 0.8},
        },
    }


def test_mutation_is_refused_at_every_level(pair: tuple[Any, Any]) -> None:
    _, decoded = pair
    assert decoded._is_sealed() and decoded.header._is_sealed()
    assert decoded.header.stamp._is_sealed()
    with pytest.raises(SealedMessageError):
        decoded.header.frame_id = "other"
    with pytest.raises(SealedMessageError):
        decoded.header.stamp.sec = 1
    with pytest.raises(SealedMessageError):
        del decoded.header
    decoded._seal()  # idempotent on a decoded message
    assert decoded._is_sealed()


def test_copies_are_equal_and_unsealed(pair: tuple[Any, Any]) -> None:
    built, decoded = pair
    for twin in (copy.deepcopy(decoded), decoded.model_copy()):
        assert twin == built and not twin._is_sealed()
        assert twin.model_fields_set == set(type(built).model_fields)
        twin.header.frame_id = "changed"  # writable now, and the original is untouched
        assert decoded.header.frame_id == built.header.frame_id
    shallow = copy.copy(decoded)
    assert shallow == built and not shallow._is_sealed()
    updated = decoded.model_copy(update={"header": built.header.model_copy()})
    assert updated == built and not updated._is_sealed()


def test_pickle_keeps_value_and_seal(pair: tuple[Any, Any]) -> None:
    built, decoded = pair
    back = pickle.loads(pickle.dumps(decoded))
    assert back == built
    assert back.model_fields_set == set(type(built).model_fields)
    assert back._is_sealed()
    with pytest.raises(SealedMessageError):
        back.header = built.header


def test_decoded_message_can_be_nested_in_a_new_one() -> None:
    decoded = deserialize(serialize(_pose_stamped()), type(_pose_stamped()))
    outer = type(decoded)(header=decoded.header, pose=decoded.pose)
    assert outer == decoded and not outer._is_sealed()
    assert type(decoded).model_validate(decoded) is decoded


def test_unknown_attribute_still_raises_attribute_error(pair: tuple[Any, Any]) -> None:
    _, decoded = pair
    with pytest.raises(AttributeError, match="no_such_field"):
        decoded.no_such_field  # noqa: B018


@pytest.mark.parametrize("wrap", [bytes, bytearray, memoryview])
def test_decoded_lists_and_arrays_are_sealed(wrap: Any) -> None:
    built = _cloud()
    decoded = deserialize(wrap(serialize(built)), type(built))
    assert decoded == built
    assert type(decoded.fields) is SealedList
    with pytest.raises(SealedMessageError):
        decoded.fields.append(decoded.fields[0])
    assert not decoded.data.flags.writeable
    with pytest.raises(ValueError, match="read-only"):
        decoded.data[0] = 1
    with pytest.raises(SealedMessageError):
        decoded.fields[0].name = "z"
