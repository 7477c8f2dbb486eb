"""CDR bytes equal to rosbags' for random messages of ROS 2's test interface files.

The files come from Debian's ``ros2-test-interface-files`` (the same files as Jazzy's
``test_interface_files``), installed by ``.ci/run``; the test skips where they are missing.
Types with a wstring are left out: rosbags cannot encode wstring.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from aiorobo import idl
from aiorobo.codec import deserialize, serialize
from aiorobo.codegen import build_classes
from tests.codec.codec_helpers import same_message, to_rosbags
from tests.codec.codec_strategies import has_wstring, messages

TEST_FILES = Path("/usr/share/test_interface_files")
PACKAGE = "test_interface_files"

rosbags_typesys = pytest.importorskip("rosbags.typesys")


def _message_texts() -> dict[str, str]:
    if not (TEST_FILES / "msg").is_dir():
        return {}
    return {
        f"{PACKAGE}/msg/{p.stem}": p.read_text(encoding="utf-8")
        for p in sorted((TEST_FILES / "msg").glob("*.msg"))
    }


TEXTS = _message_texts()
pytestmark = pytest.mark.skipif(
    not TEXTS, reason="ros2-test-interface-files is not installed (Debian package; .ci/run)"
)


@pytest.fixture(scope="module")
def classes() -> dict[str, type]:
    specs = {name: idl.parse_message(text, name) for name, text in TEXTS.items()}
    return build_classes(specs)


@pytest.fixture(scope="module")
def store() -> Any:
    store = rosbags_typesys.get_typestore(rosbags_typesys.Stores.ROS2_JAZZY)
    types: dict[str, Any] = {}
    for name, text in TEXTS.items():
        if "wstring" not in text:
            types.update(rosbags_typesys.get_types_from_msg(text, name))
    store.register(types)
    return store


def _comparable(classes: dict[str, type]) -> list[str]:
    return sorted(n for n, cls in classes.items() if not has_wstring(cls))


def test_the_test_types_are_covered(classes: dict[str, type]) -> None:
    names = _comparable(classes)
    assert len(names) >= 9
    assert {f"{PACKAGE}/msg/{n}" for n in ("BasicTypes", "Arrays", "Strings")} <= set(names)


@settings(max_examples=120, deadline=None, suppress_health_check=list(HealthCheck))
@given(data=st.data())
def test_random_messages_serialize_as_rosbags_does(
    data: st.DataObject, classes: dict[str, type], store: Any
) -> None:
    name = data.draw(st.sampled_from(_comparable(classes)))
    msg = data.draw(messages(classes[name]))
    ours = serialize(msg)
    theirs = bytes(store.serialize_cdr(to_rosbags(msg, store), name))
    assert ours.hex(" ") == theirs.hex(" ")
    assert same_message(deserialize(ours, type(msg)), msg)
