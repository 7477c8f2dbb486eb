"""Loading files, packages and trees; InterfaceSet lookups and resolution."""

from __future__ import annotations

from pathlib import Path

import pytest

from aiorobo import InterfaceError
from aiorobo.idl import (
    ActionSpec,
    InterfaceSet,
    MessageSpec,
    ServiceSpec,
    load_package,
    load_tree,
    parse_file,
    parse_message,
)

INTERFACES = Path(__file__).resolve().parents[2] / "interfaces"


def write(root: Path, relative: str, text: str) -> Path:
    path = root / relative
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text)
    return path


def test_shipped_tree_counts(shipped: InterfaceSet) -> None:
    files = [p for p in INTERFACES.rglob("*") if p.suffix in (".msg", ".srv", ".action")]
    assert len(files) == 224
    assert len(shipped.messages(derived=False)) == 189
    assert len(shipped.services(derived=False)) == 32
    assert len(shipped.actions()) == 3
    # every service adds 3 messages, every action 10 messages and 2 services
    assert len(shipped.messages()) == 189 + 3 * 32 + 10 * 3
    assert len(shipped.services()) == 32 + 2 * 3
    assert len(shipped) == len(shipped.messages()) + len(shipped.services()) + 3
    packages = {name.split("/")[0] for name in shipped}
    assert len(packages) == 25


def test_lookup_by_every_canonical_name(shipped: InterfaceSet) -> None:
    assert isinstance(shipped["std_msgs/msg/String"], MessageSpec)
    assert isinstance(shipped("example_interfaces/srv/AddTwoInts"), ServiceSpec)
    assert isinstance(shipped["example_interfaces/action/Fibonacci"], ActionSpec)
    assert isinstance(shipped["example_interfaces/action/Fibonacci_SendGoal"], ServiceSpec)
    event = shipped["example_interfaces/action/Fibonacci_GetResult_Event"]
    assert isinstance(event, MessageSpec)
    assert "tf2_msgs/action/LookupTransform_FeedbackMessage" in shipped
    with pytest.raises(InterfaceError, match="unknown type pkg/msg/Nope"):
        shipped("pkg/msg/Nope")
    with pytest.raises(KeyError):
        shipped["pkg/msg/Nope"]


def test_parse_file_layout_and_paths(tmp_path: Path) -> None:
    path = write(tmp_path, "my_pkg/msg/Thing.msg", "# c\nint32 x\nHeader h\n")
    spec = parse_file(path)
    assert isinstance(spec, MessageSpec)
    assert spec.name == "my_pkg/msg/Thing"
    assert spec.path == str(path)
    assert spec.source == "# c\nint32 x\nHeader h\n"
    assert spec.fields[1].type.base == "my_pkg/msg/Header"
    service = parse_file(write(tmp_path, "my_pkg/srv/Do.srv", "---\nbool ok\n"))
    assert isinstance(service, ServiceSpec) and service.name == "my_pkg/srv/Do"
    action = parse_file(write(tmp_path, "my_pkg/action/Go.action", "---\n---\n"))
    assert isinstance(action, ActionSpec) and action.name == "my_pkg/action/Go"


@pytest.mark.parametrize(
    ("relative", "fragment"),
    [
        ("my_pkg/msg/Thing.txt", "end in .msg"),
        ("my_pkg/srv/Thing.msg", "folder named 'msg'"),
        ("My-Pkg/msg/Thing.msg", "invalid package name"),
        ("my_pkg/msg/thing.msg", "invalid type name"),
    ],
)
def test_parse_file_rejects_bad_layouts(tmp_path: Path, relative: str, fragment: str) -> None:
    path = write(tmp_path, relative, "int32 x\n")
    with pytest.raises(InterfaceError, match=fragment) as info:
        parse_file(path)
    assert info.value.path == str(path)


def test_parse_file_errors_carry_the_path(tmp_path: Path) -> None:
    path = write(tmp_path, "p/msg/T.msg", "int32 x\nint32 x\n")
    with pytest.raises(InterfaceError) as info:
        parse_file(path)
    assert str(info.value).startswith(f"{path}:2:7: duplicate field name")


def test_unreadable_files(tmp_path: Path) -> None:
    with pytest.raises(InterfaceError, match="cannot read"):
        parse_file(tmp_path / "p/msg/Missing.msg")
    path = tmp_path / "p/msg/Bin.msg"
    path.parent.mkdir(parents=True)
    path.write_bytes(b"int32 x \xff\xfe\n")
    with pytest.raises(InterfaceError, match="not UTF-8"):
        parse_file(path)
    with pytest.raises(InterfaceError, match="not a package folder"):
        load_package(tmp_path / "nothing")
    with pytest.raises(InterfaceError, match="not a folder"):
        load_tree(tmp_path / "nothing")


def test_load_package_reads_all_kinds(tmp_path: Path) -> None:
    write(tmp_path, "p/msg/B.msg", "int8 b\n")
    write(tmp_path, "p/msg/A.msg", "int8 a\n")
    write(tmp_path, "p/msg/notes.txt", "ignored\n")
    write(tmp_path, "p/srv/S.srv", "---\n")
    write(tmp_path, "p/action/X.action", "---\n---\n")
    names = [spec.name for spec in load_package(tmp_path / "p")]
    assert names == ["p/msg/A", "p/msg/B", "p/srv/S", "p/action/X"]


def test_user_tree_referring_to_shipped_packages(tmp_path: Path) -> None:
    user = tmp_path / "src"
    write(user, "repo/robot_msgs/msg/Pose.msg", "std_msgs/Header header\ngeometry_msgs/Pose p\n")
    write(user, "repo/robot_msgs/srv/Plan.srv", "Pose goal\n---\nPose[] path\n")
    both = load_tree(user, INTERFACES)
    assert "robot_msgs/srv/Plan_Event" in both
    hash_ = both.type_hash("robot_msgs/srv/Plan")
    assert hash_.startswith("RIHS01_") and len(hash_) == 71
    with pytest.raises(InterfaceError) as info:
        load_tree(user)
    error = info.value
    assert error.path == str(user / "repo/robot_msgs/msg/Pose.msg")
    assert (error.line, error.column) == (1, 1)
    assert "unknown type std_msgs/Header" in error.reason
    assert "package 'std_msgs' is not loaded" in error.reason
    unresolved = load_tree(user, resolve=False)
    assert "robot_msgs/msg/Pose" in unresolved


def test_resolve_names_line_and_column(tmp_path: Path) -> None:
    write(tmp_path, "p/msg/A.msg", "int32 x\n\n  Missing m  # no such type\n")
    with pytest.raises(InterfaceError) as info:
        load_tree(tmp_path)
    error = info.value
    assert (error.path, error.line, error.column) == (str(tmp_path / "p/msg/A.msg"), 3, 3)
    assert "unknown type p/Missing: field 'm' of p/msg/A" in error.reason


def test_implicit_event_needs_service_msgs(tmp_path: Path) -> None:
    write(tmp_path, "p/srv/S.srv", "int8 a\n---\n")
    with pytest.raises(InterfaceError, match="service_msgs/ServiceEventInfo") as info:
        load_tree(tmp_path)
    assert info.value.path == str(tmp_path / "p/srv/S.srv")


def test_resolve_rejects_services_used_as_fields_and_cycles() -> None:
    interfaces = InterfaceSet(
        [parse_message("p/Self me\n", "p/msg/Self"), parse_message("int8 x\n", "p/msg/Ok")]
    )
    with pytest.raises(InterfaceError, match="recursive message: p/Self -> p/Self"):
        interfaces.resolve()
    loop = InterfaceSet([parse_message("B[] b\n", "p/msg/A"), parse_message("A a\n", "p/msg/B")])
    with pytest.raises(InterfaceError, match="recursive message: p/A -> p/B -> p/A"):
        loop.resolve()


def test_duplicates(tmp_path: Path, shipped: InterfaceSet) -> None:
    spec = parse_message("int8 x\n", "p/msg/T", path="one.msg")
    interfaces = InterfaceSet([spec, spec])  # the same spec twice is fine
    assert len(interfaces) == 1
    with pytest.raises(InterfaceError, match=r"p/msg/T is defined twice \(one.msg and two.msg\)"):
        interfaces.add(parse_message("int16 x\n", "p/msg/T", path="two.msg"))
    merged = InterfaceSet(shipped)  # type: ignore[arg-type]
    assert set(merged) == set(shipped)


def test_every_hash_is_distinct_and_cached(shipped: InterfaceSet) -> None:
    hashes = {name: shipped.type_hash(name) for name in shipped}
    assert len(set(hashes.values())) == len(hashes)
    assert all(shipped.type_hash(name) is hashes[name] for name in shipped)
