"""ROS 2 command-line arguments and YAML parameter files (aiorobo.args)."""

from __future__ import annotations

from pathlib import Path

import pytest

from aiorobo._errors import AioroboError, InvalidNameError, ParameterError
from aiorobo.args import (
    ArgumentError,
    ParameterEntry,
    load_parameter_file,
    match_node_pattern,
    parse_param_assignment,
    parse_param_rule,
    parse_param_value,
    parse_parameter_file,
    parse_ros_args,
    remove_ros_args,
)
from aiorobo.names import RemapRule


def test_arguments_outside_ros_sections_are_kept_in_order() -> None:
    args = parse_ros_args(
        ["prog", "a", "--ros-args", "-r", "x:=y", "--", "b", "--ros-args", "-p", "n:=1", "--", "--"]
    )
    assert args.remaining == ("prog", "a", "b", "--")
    assert args.remaps == (RemapRule("x", "y"),)
    assert args.parameters == (ParameterEntry("/**", {"n": 1}, "-p n:=1"),)
    assert remove_ros_args(["prog", "--ros-args", "-r", "a:=b"]) == ["prog"]
    assert parse_ros_args(["prog", "-r", "a:=b"]).remaining == ("prog", "-r", "a:=b")


def test_remaps_and_the_special_node_and_namespace_rules() -> None:
    args = parse_ros_args(
        [
            "--ros-args",
            "--remap",
            "__ns:=/robot1",
            "-r",
            "__node:=speaker",
            "-r",
            "listener:__ns:=/other",
            "-r",
            "chatter:=talk",
        ]
    )
    assert args.namespace == "/robot1"
    assert args.node_name == "speaker"
    assert args.resolve_node("talker", "/") == ("speaker", "/robot1")
    assert args.resolve_node("listener", "/") == ("speaker", "/robot1")
    assert parse_ros_args([]).namespace is None and parse_ros_args([]).node_name is None
    with pytest.raises(InvalidNameError, match="invalid remap rule 'oops'"):
        parse_ros_args(["--ros-args", "-r", "oops"])


@pytest.mark.parametrize(
    ("text", "value"),
    [
        ("1", 1),
        ("-7", -7),
        ("1.0", 1.0),
        ("1e3", 1000.0),
        ("2.5E-3", 0.0025),
        (".5", 0.5),
        ("true", True),
        ("False", False),
        ("hello", "hello"),
        ("'1'", "1"),
        ("[1, 2]", [1, 2]),
        ("[1.5, 2]", [1.5, 2.0]),
        ("[a, b]", ["a", "b"]),
        ("[true, false]", [True, False]),
        ("[]", []),
        ("2001-12-14", "2001-12-14"),
        ("hello world", "hello world"),
    ],
)
def test_parameter_values_are_read_as_yaml_like_rcl(text: str, value: object) -> None:
    parsed = parse_param_value(text)
    assert parsed == value
    assert type(parsed) is type(value)


@pytest.mark.parametrize(
    ("text", "fragment"),
    [
        ("", "has no value"),
        ("~", "has no value"),
        ("{a: 1}", "dict is not a parameter value"),
        ("[1, a]", "mixes INTEGER, STRING"),
        ("[[1]]", "list element"),
        ("[1", "not valid YAML"),
    ],
)
def test_bad_parameter_values(text: str, fragment: str) -> None:
    with pytest.raises(ParameterError) as caught:
        parse_param_value(text, name="p")
    assert fragment in str(caught.value) and "'p'" in str(caught.value)


def test_parameter_assignments() -> None:
    assert parse_param_assignment("speed:=1.5") == ("speed", 1.5)
    assert parse_param_assignment("a.b:=x:=y") == ("a.b", "x:=y")
    assert parse_param_rule("talker:speed:=2") == ("talker", "speed", 2)
    assert parse_param_rule("speed:=2") == ("/**", "speed", 2)
    with pytest.raises(ParameterError, match="no ':='"):
        parse_param_assignment("speed=1")
    with pytest.raises(ParameterError, match="invalid parameter name"):
        parse_param_assignment("bad name:=1")
    with pytest.raises(ParameterError, match="invalid node name"):
        parse_param_rule("bad-node:x:=1")


def test_param_flags_apply_in_command_line_order(tmp_path: Path) -> None:
    params = tmp_path / "params.yaml"
    params.write_text("/**:\n  ros__parameters:\n    speed: 3.0\n    name: file\n")
    args = parse_ros_args(
        [
            "--ros-args",
            "-p",
            "speed:=1.0",
            "--params-file",
            str(params),
            "--param",
            "name:=cli",
            "-p",
            "talker:level:=5",
        ]
    )
    assert args.params_files == (str(params),)
    assert args.parameter_overrides("/talker") == {"speed": 3.0, "name": "cli", "level": 5}
    # like rcl, a node-prefixed -p names the node key 'talker', which matches /talker only
    assert args.parameter_overrides("/ns/talker") == {"speed": 3.0, "name": "cli"}


def test_logging_enclave_and_switches() -> None:
    args = parse_ros_args(
        [
            "--ros-args",
            "--log-level",
            "debug",
            "--log-level",
            "talker.sub:=Warning",
            "--log-config-file",
            "log.conf",
            "--log-file-name",
            "run1",
            "--disable-stdout-logs",
            "--enable-rosout-logs",
            "--disable-external-lib-logs",
            "-e",
            "/secure/talker",
        ]
    )
    assert args.log_level == "DEBUG"
    assert args.logger_levels == {"talker.sub": "WARN"}
    assert (args.log_config_file, args.log_file_name) == ("log.conf", "run1")
    assert (args.stdout_logs, args.rosout_logs, args.external_lib_logs) == (False, True, False)
    assert args.enclave == "/secure/talker"


@pytest.mark.parametrize(
    ("argv", "error", "fragment"),
    [
        (["--ros-args", "--bogus"], ArgumentError, "unknown ROS arguments: --bogus"),
        (["--ros-args", "-r"], ArgumentError, "-r needs a value"),
        (["--ros-args", "-p"], ArgumentError, "-p needs a value"),
        (["--ros-args", "--log-level", "loud"], ArgumentError, "unknown level 'loud'"),
        (["--ros-args", "--log-level", ":=info"], ArgumentError, "empty logger name"),
        (["--ros-args", "-p", "x"], ParameterError, "no ':='"),
        (["--ros-args", "-e", "relative"], InvalidNameError, "must start with '/'"),
        (["--ros-args", "--params-file", "/no/such.yaml"], ParameterError, "cannot read"),
    ],
)
def test_argument_errors(argv: list[str], error: type[Exception], fragment: str) -> None:
    with pytest.raises(error) as caught:
        parse_ros_args(argv)
    assert fragment in str(caught.value)
    assert isinstance(caught.value, AioroboError) and isinstance(caught.value, ValueError)


PARAMS = """\
/**:
  ros__parameters:
    use_sim_time: false
    rate: 10.0
talker:
  ros__parameters:
    rate: 20.0
    motor:
      kp: 1.5
      limits: {lo: -1, hi: 1}
    names: [a, b]
/robot1:
  talker:
    ros__parameters:
      rate: 30.0
/*/talker:
  ros__parameters:
    wildcard_one: true
/**/talker:
  ros__parameters:
    wildcard_any: 1
/**:
  ros__parameters:
    rate: 5.0
"""


def test_parameter_file_entries_keep_file_order_and_patterns() -> None:
    entries = parse_parameter_file(PARAMS)
    assert [entry.pattern for entry in entries] == [
        "/**",
        "/talker",
        "/robot1/talker",
        "/*/talker",
        "/**/talker",
        "/**",
    ]
    assert entries[1].values == {
        "rate": 20.0,
        "motor.kp": 1.5,
        "motor.limits.lo": -1,
        "motor.limits.hi": 1,
        "names": ["a", "b"],
    }
    assert entries[1].source == "<parameters>:6"  # the ros__parameters line


@pytest.mark.parametrize(
    ("node", "expected"),
    [
        (
            "/talker",
            {
                "use_sim_time": False,
                "rate": 5.0,
                "motor.kp": 1.5,
                "motor.limits.lo": -1,
                "motor.limits.hi": 1,
                "names": ["a", "b"],
                "wildcard_any": 1,
            },
        ),
        (
            "/robot1/talker",
            {"use_sim_time": False, "rate": 5.0, "wildcard_one": True, "wildcard_any": 1},
        ),
        ("/a/b/talker", {"use_sim_time": False, "rate": 5.0, "wildcard_any": 1}),
        ("/listener", {"use_sim_time": False, "rate": 5.0}),
    ],
)
def test_load_parameter_file_for_a_node(node: str, expected: dict[str, object]) -> None:
    assert load_parameter_file(PARAMS, node) == expected


def test_load_parameter_file_from_a_path(tmp_path: Path) -> None:
    path = tmp_path / "p.yaml"
    path.write_text("talker:\n  ros__parameters:\n    a: 1\n")
    assert load_parameter_file(path, "/talker") == {"a": 1}
    assert load_parameter_file(str(path), "/talker") == {"a": 1}
    empty = tmp_path / "empty.yaml"
    empty.write_text("")
    assert load_parameter_file(empty, "/talker") == {}


@pytest.mark.parametrize(
    ("pattern", "fqn", "matches"),
    [
        ("/**", "/talker", True),
        ("/**", "/a/b/talker", True),
        ("talker", "/talker", True),
        ("talker", "/ns/talker", False),
        ("/*/talker", "/ns/talker", True),
        ("/*/talker", "/talker", False),
        ("/*/talker", "/a/b/talker", False),
        ("/**/talker", "/talker", True),
        ("/**/talker", "/a/b/talker", True),
        ("/ns/*", "/ns/anything", True),
        ("/ns/*", "/ns", False),
        ("/robot1/talker", "/robot1/talker", True),
        ("/robot1/talker", "/robot1/talker2", False),
    ],
)
def test_match_node_pattern(pattern: str, fqn: str, matches: bool) -> None:
    assert match_node_pattern(pattern, fqn) is matches


@pytest.mark.parametrize(
    ("text", "fragment"),
    [
        ("- a\n- b\n", "expected a mapping of node names"),
        ("ros__parameters:\n  a: 1\n", "<parameters>:1: 'ros__parameters' must be under a node"),
        ("talker:\n  a: 1\n", "<parameters>:2: expected 'ros__parameters:'"),
        ("talker:\n  ros__parameters: [1, 2]\n", "must hold a mapping"),
        ("talker:\n  ros__parameters:\n    a: [1, x]\n", "<parameters>:3: parameter 'a'"),
        ("talker:\n  ros__parameters:\n    a:\n", "<parameters>:3: parameter 'a' has no value"),
        ("talker:\n  ros__parameters:\n    a: {b: [[1]]}\n", "parameter 'a.b'"),
        ("bad-name:\n  ros__parameters:\n    a: 1\n", "invalid node name token 'bad-name'"),
        ("talker:\n  ros__parameters:\n    'a b': 1\n", "invalid parameter name 'a b'"),
        ("talker: [\n", "invalid YAML"),
    ],
)
def test_malformed_parameter_files_say_where_and_why(text: str, fragment: str) -> None:
    with pytest.raises(ParameterError) as caught:
        parse_parameter_file(text)
    assert fragment in str(caught.value)


def test_errors_name_the_file(tmp_path: Path) -> None:
    path = tmp_path / "bad.yaml"
    path.write_text("talker:\n  a: 1\n")
    with pytest.raises(ParameterError, match=rf"{path}:2: expected 'ros__parameters:'"):
        parse_parameter_file(path)
    with pytest.raises(ParameterError, match=rf"{path}:2"):
        parse_ros_args(["--ros-args", "--params-file", str(path)])
