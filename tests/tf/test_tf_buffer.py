"""The Buffer's storage rules, error boundaries and messages, bad input, and the frames
report, exactly as tf2 has them."""

from __future__ import annotations

import logging
import math

import pydantic
import pytest

import aiorobo
from aiorobo.tf import (
    Buffer,
    ConnectivityError,
    ExtrapolationError,
    InvalidArgument,
    LookupError,
    TransformError,
    quaternion_from_euler,
)
from interfaces.builtin_interfaces.msg import Time
from interfaces.geometry_msgs.msg import Quaternion, Transform, TransformStamped, Vector3
from interfaces.std_msgs.msg import Header

NS = 1_000_000_000
UNIT = (0.0, 0.0, 0.0, 1.0)


def stamped(parent: str, child: str, stamp_ns: int, x: float = 0.0, q=UNIT) -> TransformStamped:
    sec, nanosec = divmod(stamp_ns, NS)
    return TransformStamped(
        header=Header(stamp=Time(sec=sec, nanosec=nanosec), frame_id=parent),
        child_frame_id=child,
        transform=Transform(
            translation=Vector3(x=x), rotation=Quaternion(x=q[0], y=q[1], z=q[2], w=q[3])
        ),
    )


def test_errors_are_aiorobo_errors_with_tf2_python_aliases() -> None:
    import aiorobo.tf as tf

    for error in (LookupError, ConnectivityError, ExtrapolationError, InvalidArgument):
        assert issubclass(error, TransformError) and issubclass(error, aiorobo.AioroboError)
    assert issubclass(tf.TransformTimeout, TimeoutError)
    assert tf.LookupException is LookupError and tf.TimeoutException is tf.TransformTimeout


def test_extrapolation_boundaries_are_exact() -> None:
    buffer = Buffer()
    buffer.set_pose("b", "a", 1 * NS, (1.0, 0, 0, *UNIT))
    buffer.set_pose("b", "a", 2 * NS, (3.0, 0, 0, *UNIT))
    assert buffer.lookup_pose("a", "b", 1 * NS)[0][0] == 1.0
    assert buffer.lookup_pose("a", "b", 2 * NS)[0][0] == 3.0
    assert buffer.lookup_pose("a", "b", 1 * NS + NS // 4)[0][0] == pytest.approx(1.5)
    with pytest.raises(ExtrapolationError) as past:
        buffer.lookup_pose("a", "b", 1 * NS - 1)
    assert str(past.value) == (
        "Lookup would require extrapolation into the past.  Requested time 0.999999999 but the "
        "earliest data is at time 1.000000000, when looking up transform from frame [b] to "
        "frame [a]"
    )
    with pytest.raises(ExtrapolationError) as future:
        buffer.lookup_pose("a", "b", 2 * NS + 1)
    assert (
        "extrapolation into the future.  Requested time 2.000000001 but the latest data is at "
        "time 2.000000000"
    ) in str(future.value)


def test_one_sample_only_answers_its_own_time() -> None:
    buffer = Buffer()
    buffer.set_pose("b", "a", 5 * NS, (1.0, 0, 0, *UNIT))
    assert buffer.lookup_pose("a", "b", 5 * NS)[1] == 5 * NS
    with pytest.raises(ExtrapolationError, match=r"at time 5\.000000001, but only time 5\.0+ is"):
        buffer.lookup_pose("a", "b", 5 * NS + 1)


def test_connectivity_and_lookup_errors_have_tf2_messages() -> None:
    buffer = Buffer()
    buffer.set_pose("b", "a", 1 * NS, (1.0, 0, 0, *UNIT))
    buffer.set_pose("y", "x", 1 * NS, (1.0, 0, 0, *UNIT))
    with pytest.raises(ConnectivityError) as error:
        buffer.lookup_pose("a", "y", 1 * NS)
    assert str(error.value) == (
        "Could not find a connection between 'a' and 'y' because they are not part of the same "
        "tree.Tf has two or more unconnected trees."
    )
    with pytest.raises(ConnectivityError):
        buffer.lookup_pose("a", "y")  # the latest common time finds no common parent either
    with pytest.raises(LookupError, match=r'^"nope" passed to lookupTransform argument '):
        buffer.lookup_pose("a", "nope")
    with pytest.raises(InvalidArgument, match="frame_ids cannot start with a '/'"):
        buffer.lookup_pose("/a", "b")
    with pytest.raises(InvalidArgument, match="frame_ids cannot be empty"):
        buffer.lookup_pose("", "b")
    assert buffer.lookup_pose("never", "never")[0] == (0.0, 0.0, 0.0, *UNIT)  # identity


def test_dynamic_expire_after_cache_time_and_statics_never() -> None:
    buffer = Buffer(cache_time=2.0)
    buffer.set_pose("laser", "base", 0, (0.5, 0, 0, *UNIT), is_static=True)
    buffer.set_pose("base", "odom", 10 * NS, (1.0, 0, 0, *UNIT))
    buffer.set_pose("base", "odom", 12 * NS, (2.0, 0, 0, *UNIT))  # 10 s is kept: 10 + 2 == 12
    assert buffer.lookup_pose("odom", "base", 10 * NS)[0][0] == 1.0
    buffer.set_pose("base", "odom", 12 * NS + 1, (2.0, 0, 0, *UNIT))  # now 10 s is too old
    with pytest.raises(ExtrapolationError, match="into the past"):
        buffer.lookup_pose("odom", "base", 10 * NS)
    assert buffer.lookup_pose("odom", "laser", 12 * NS)[0][0] == 2.5
    with pytest.raises(ExtrapolationError):  # the dynamic link limits it, not the static one
        buffer.lookup_pose("odom", "laser", 1000 * NS)
    assert buffer.lookup_pose("base", "laser", 10_000 * NS)[0][0] == 0.5  # static: any time


def test_old_and_repeated_data_are_refused_with_a_log_and_nothing_lost(
    caplog: pytest.LogCaptureFixture,
) -> None:
    buffer = Buffer(cache_time=1.0)
    buffer.set_pose("b", "a", 5 * NS, (5.0, 0, 0, *UNIT))
    assert buffer.set_pose("b", "a", 4 * NS, (4.0, 0, 0, *UNIT))  # 4 + 1 == 5: still accepted
    with caplog.at_level(logging.WARNING, logger="aiorobo.tf"):
        assert not buffer.set_pose("b", "a", 4 * NS - 1, (4.0, 0, 0, *UNIT))
        assert not buffer.set_pose("b", "a", 5 * NS, (9.0, 0, 0, *UNIT))
    assert "TF_OLD_DATA ignoring data from the past for frame b at time 3.999999999" in caplog.text
    assert "TF_REPEATED_DATA ignoring data with redundant timestamp for frame b (parent a)" in (
        caplog.text
    )
    assert buffer.rejected == {"TF_OLD_DATA": 1, "TF_REPEATED_DATA": 1}
    assert buffer.lookup_pose("a", "b", 5 * NS)[0][0] == 5.0
    assert buffer.lookup_pose("a", "b", 4 * NS)[0][0] == 4.0


@pytest.mark.parametrize(
    ("parent", "child", "pose", "code"),
    [
        ("a", "a", (0, 0, 0, *UNIT), "TF_SELF_TRANSFORM"),
        ("a", "", (0, 0, 0, *UNIT), "TF_NO_CHILD_FRAME_ID"),
        ("", "b", (0, 0, 0, *UNIT), "TF_NO_FRAME_ID"),
        ("a", "b", (math.nan, 0, 0, *UNIT), "TF_NAN_INPUT"),
        ("a", "b", (0, 0, 0, 0.0, 0.0, math.nan, 1.0), "TF_NAN_INPUT"),
        ("a", "b", (0, 0, 0, 0.0, 0.0, 0.0, 2.0), "TF_DENORMALIZED_QUATERNION"),
    ],
)
def test_bad_transforms_are_refused_logged_once_per_source_and_lose_nothing(
    caplog: pytest.LogCaptureFixture,
    parent: str,
    child: str,
    pose: tuple[float, float, float, float, float, float, float],
    code: str,
) -> None:
    buffer = Buffer()
    buffer.set_pose("b", "a", 1 * NS, (1.0, 0, 0, *UNIT), authority="good")
    with caplog.at_level(logging.ERROR, logger="aiorobo.tf"):
        for stamp in (2, 3, 4):
            assert not buffer.set_pose(child, parent, stamp * NS, pose, authority="bad")
    lines = [r.getMessage() for r in caplog.records if r.getMessage().startswith(code)]
    assert len(lines) == 1, caplog.text  # once per source
    assert 'authority "bad"' in lines[0]
    assert buffer.rejected[code] == 3
    assert buffer.lookup_pose("a", "b")[0][0] == 1.0
    assert buffer.frame_names() == ["b", "a"]


def test_a_leading_slash_is_stripped_with_a_warning(caplog: pytest.LogCaptureFixture) -> None:
    buffer = Buffer()
    with caplog.at_level(logging.WARNING, logger="aiorobo.tf"):
        assert buffer.set_transform(stamped("/odom", "/base_link", 1 * NS, x=2.0))
    assert "TF_LEADING_SLASH" in caplog.text and "stripped" in caplog.text
    assert buffer.frame_names() == ["base_link", "odom"]
    assert buffer.lookup_pose("odom", "base_link")[0][0] == 2.0


def test_a_stamp_of_zero_on_a_dynamic_transform_is_stored_at_zero_with_a_warning(
    caplog: pytest.LogCaptureFixture,
) -> None:
    buffer = Buffer()
    with caplog.at_level(logging.WARNING, logger="aiorobo.tf"):
        assert buffer.set_transform(stamped("odom", "base", 0, x=1.0))
    assert "TF_ZERO_STAMP" in caplog.text
    assert buffer.lookup_pose("odom", "base") == ((1.0, 0.0, 0.0, *UNIT), 0)
    buffer.set_transform(stamped("odom", "base", 20 * NS, x=2.0))  # the zero sample expires
    with pytest.raises(ExtrapolationError):
        buffer.lookup_pose("odom", "base", 1)


def test_two_parents_for_one_child_keeps_the_newest_and_warns(
    caplog: pytest.LogCaptureFixture,
) -> None:
    buffer = Buffer()
    buffer.set_pose("b", "a", 1 * NS, (1.0, 0, 0, *UNIT))
    buffer.set_pose("c", "a", 1 * NS, (5.0, 0, 0, *UNIT))
    buffer.set_pose("c", "a", 3 * NS, (5.0, 0, 0, *UNIT))
    with caplog.at_level(logging.WARNING, logger="aiorobo.tf"):
        buffer.set_pose("b", "c", 2 * NS, (1.0, 0, 0, *UNIT))
    assert 'TF_REPARENT: frame "b" had parent "a", now "c"' in caplog.text
    assert buffer.parent_of("b") == "c"
    assert buffer.lookup_pose("a", "b")[0][0] == 6.0  # latest: through c
    assert buffer.lookup_pose("a", "b", 1 * NS)[0][0] == 1.0  # at 1 s: still from a directly


def test_a_loop_in_the_tree_is_a_lookup_error_not_a_hang(caplog: pytest.LogCaptureFixture) -> None:
    buffer = Buffer()
    buffer.set_pose("b", "a", 1 * NS, (1.0, 0, 0, *UNIT))
    with caplog.at_level(logging.WARNING, logger="aiorobo.tf"):
        buffer.set_pose("a", "b", 1 * NS, (1.0, 0, 0, *UNIT))
    assert "TF_LOOP" in caplog.text
    buffer.set_pose("z", "y", 1 * NS, (1.0, 0, 0, *UNIT))
    with pytest.raises(LookupError, match="The tf tree is invalid because it contains a loop"):
        buffer.lookup_pose("z", "b", 1 * NS)
    assert buffer.lookup_pose("y", "z")[0][0] == 1.0  # the rest of the buffer still works


def test_the_frames_report_as_tf2_yaml_and_as_a_structure() -> None:
    buffer = Buffer()
    buffer.set_transform(stamped("odom", "base_link", 1 * NS), authority="/robot")
    buffer.set_transform(stamped("odom", "base_link", 3 * NS), authority="/robot")
    buffer.set_pose("laser", "base_link", 0, (0.1, 0, 0, *UNIT), "/static", is_static=True)
    assert buffer.all_frames_as_yaml() == (
        "base_link: \n"
        "  parent: 'odom'\n"
        "  broadcaster: '/robot'\n"
        "  rate: 1.000\n"
        "  most_recent_transform: 3.000000000\n"
        "  oldest_transform: 1.000000000\n"
        "  buffer_length: 2.000\n"
        "laser: \n"
        "  parent: 'base_link'\n"
        "  broadcaster: '/static'\n"
        "  rate: 10000.000\n"
        "  most_recent_transform: 0.000000000\n"
        "  oldest_transform: 0.000000000\n"
        "  buffer_length: 0.000\n"
    )
    assert "  transform_delay: 1.500\n" in buffer.all_frames_as_yaml(current_time_ns=4_500_000_000)
    rows = buffer.all_frames()
    assert list(rows) == ["base_link", "laser"]
    assert rows["base_link"]["parent"] == "odom" and rows["base_link"]["samples"] == 2
    assert rows["base_link"]["most_recent_transform"] == 3 * NS
    assert rows["base_link"]["broadcaster"] == "/robot" and rows["base_link"]["rate"] == 1.0
    assert rows["laser"]["static"] is True
    assert buffer.all_frames_as_string() == (
        "Frame base_link exists with parent odom.\nFrame laser exists with parent base_link.\n"
    )
    assert Buffer().all_frames_as_yaml() == "[]"


def test_set_transforms_reads_transform_stamped_messages() -> None:
    buffer = Buffer()
    yaw = quaternion_from_euler(0, 0, math.pi / 2)
    count = buffer.set_transforms(
        [stamped("map", "odom", 1 * NS, x=1.0, q=yaw), stamped("odom", "base", 1 * NS, x=2.0)]
    )
    assert count == 2 and buffer.stored == 2
    pose, _ = buffer.lookup_pose("map", "base")
    assert pose[:3] == pytest.approx((1.0, 2.0, 0.0))
    message = buffer.lookup_transform_core("map", "base", Time(sec=1))
    assert message.header.frame_id == "map" and message.child_frame_id == "base"
    assert message.header.stamp == Time(sec=1, nanosec=0)
    assert message.transform.translation.y == pytest.approx(2.0)
    assert buffer.can_transform("map", "base") and not buffer.can_transform("map", "nope")
    assert buffer.can_transform("map", "base", 5.0, return_debug_tuple=True)[1].startswith(
        "Lookup would require extrapolation at time 5.000000000, but only time 1.000000000 is"
    )
    with pytest.raises(InvalidArgument):
        buffer.can_transform("map", "/base")


def test_lookup_transform_full_travels_through_a_fixed_frame() -> None:
    buffer = Buffer()
    buffer.set_pose("base", "odom", 1 * NS, (1.0, 0, 0, *UNIT))
    buffer.set_pose("base", "odom", 2 * NS, (3.0, 0, 0, *UNIT))
    buffer.set_pose("laser", "base", 0, (0.5, 0, 0, *UNIT), is_static=True)
    # where the laser was at 1 s, seen from the base at 2 s
    t = buffer.lookup_transform_core  # (the sync form is tested through the async one too)
    assert t("base", "laser").transform.translation.x == 0.5
    assert buffer.can_transform_full("base", 2.0, "laser", 1.0, "odom")
    assert not buffer.can_transform_full("base", 2.0, "laser", 0.5, "odom")


def test_lookup_results_are_the_same_message_as_a_constructed_one() -> None:
    """The fast builder (packed CDR, decoded) equals a validated TransformStamped, for frame
    ids of every length modulo the CDR alignments; the result is sealed."""
    from aiorobo.tf import transform_stamped

    pose = (1.5, -2.0, 3.25, 0.0, 0.0, math.sqrt(0.5), math.sqrt(0.5))
    for n in range(10):
        for m in range(0, 10, 3):
            parent, child = "p" * n, "c" * m + "é"
            fast = transform_stamped(pose, 12 * NS + 345, parent, child)
            slow = stamped(parent, child, 12 * NS + 345, x=1.5, q=pose[3:])
            slow.transform.translation.y, slow.transform.translation.z = -2.0, 3.25
            assert fast == slow
            assert aiorobo.serialize(fast) == aiorobo.serialize(slow)
    with pytest.raises(aiorobo.SealedMessageError):
        fast.child_frame_id = "other"


def test_a_looked_up_transform_is_the_sealed_message_a_validated_one_equals() -> None:
    buffer = Buffer()
    buffer.set_pose("laser", "base", 2 * NS + 5, (1, 2, 3, 0, 0, 0, 1))  # ints are stored as floats
    result = buffer.lookup_transform_core("base", "laser", Time(sec=2, nanosec=5))
    expected = stamped("base", "laser", 2 * NS + 5, x=1.0)
    expected.transform.translation.y, expected.transform.translation.z = 2.0, 3.0
    assert result == expected
    assert type(result) is TransformStamped and type(result.transform.rotation) is Quaternion
    assert [type(v) for v in (result.transform.translation.x, result.transform.rotation.w)] == [
        float,
        float,
    ]
    assert aiorobo.deserialize(aiorobo.serialize(result), TransformStamped) == expected
    with pytest.raises(aiorobo.SealedMessageError):
        result.header.frame_id = "elsewhere"
    copy = result.model_copy()
    copy.header.frame_id = "elsewhere"  # a mutable copy validates as any message does
    with pytest.raises(pydantic.ValidationError):
        copy.transform.translation.x = "far"  # type: ignore[assignment]


@pytest.mark.parametrize(
    "args",
    [
        ("laser", "base", NS, (1.0, 0.0, 0.0)),  # six values short
        ("laser", "base", NS, (1.0, 0.0, 0.0, "x", 0.0, 0.0, 1.0)),
        ("laser", "base", NS, None),
        (3, "base", NS, (0.0, 0.0, 0.0, *UNIT)),
        ("laser", "base", -1, (0.0, 0.0, 0.0, *UNIT)),
        ("laser", "base", 1.5, (0.0, 0.0, 0.0, *UNIT)),
    ],
)
def test_set_pose_refuses_bad_input_with_a_typed_error(args: tuple) -> None:  # type: ignore[type-arg]
    buffer = Buffer()
    buffer.set_pose("base", "odom", NS, (0.0, 0.0, 0.0, *UNIT))
    with pytest.raises(InvalidArgument):
        buffer.set_pose(*args)
    assert buffer.frame_names() == ["base", "odom"]  # nothing else lost
    assert buffer.lookup_pose("odom", "base", NS)[1] == NS


def test_transform_stamped_checks_what_it_is_given() -> None:
    from aiorobo.tf import transform_stamped

    built = transform_stamped((1, 2, 3, 0, 0, 0, 1), 7, "a", "b")  # ints become floats
    assert built == stamped("a", "b", 7, x=1.0).model_copy(
        update={"transform": Transform(translation=Vector3(x=1.0, y=2.0, z=3.0))}
    )
    assert type(built.transform.translation.y) is float
    for bad in (
        ((1, 2, 3), 7, "a", "b"),
        ((1, 2, 3, 0, 0, 0, "w"), 7, "a", "b"),
        ((1, 2, 3, 0, 0, 0, 1), -1, "a", "b"),
        ((1, 2, 3, 0, 0, 0, 1), 7, 3, "b"),
    ):
        with pytest.raises(InvalidArgument):
            transform_stamped(*bad)  # type: ignore[arg-type]
    buffer = Buffer()
    buffer.set_pose("a", "p", NS, (0.0, 0.0, 0.0, *UNIT))
    with pytest.raises(InvalidArgument):
        buffer.lookup_transform_core(5, 5)  # type: ignore[arg-type]
    with pytest.raises(InvalidArgument):
        buffer.lookup_transform_core("a", 5)  # type: ignore[arg-type]
