"""The public surface of ``aiorobo``: the exact export list, every name importable, public
module names in reprs, and the error tree (every error an AioroboError; old import paths kept)."""

from __future__ import annotations

import inspect
import pickle
import subprocess
import sys

import pytest

import aiorobo

EXPORTS = (
    "Abort",
    "Action",
    "ActionClient",
    "ActionServer",
    "ActionType",
    "AioroboError",
    "ArgumentError",
    "BagError",
    "Canceled",
    "CliError",
    "CliTimeout",
    "Client",
    "ClientGoalHandle",
    "Clock",
    "ClosedError",
    "Context",
    "DeadlineMissed",
    "DecodeError",
    "Durability",
    "EncodeError",
    "GenericSubscription",
    "GoalAborted",
    "GoalCanceled",
    "GoalPolicy",
    "GoalRejected",
    "GoalState",
    "GraphvizMissing",
    "History",
    "IncompatibleQoS",
    "IncompatibleType",
    "InterfaceError",
    "InvalidLifecycleTransition",
    "InvalidNameError",
    "InvalidTransition",
    "LaunchError",
    "LifecycleError",
    "LifecycleNode",
    "Liveliness",
    "LivelinessChanged",
    "LivelinessLost",
    "LoopRunningError",
    "Matched",
    "Message",
    "MessageInfo",
    "MessageInputError",
    "Node",
    "NotStartedError",
    "ParameterError",
    "Policy",
    "Publisher",
    "QoS",
    "QoSError",
    "Rate",
    "RawMessage",
    "Reliability",
    "RemoteParameters",
    "SealedMessageError",
    "Service",
    "ServiceError",
    "ServiceServer",
    "ServiceTimeout",
    "ServiceType",
    "ServiceUnavailable",
    "Subscription",
    "SubscriptionStatistics",
    "TargetError",
    "Timer",
    "ToolError",
    "TransitionFailed",
    "TransitionInProgress",
    "TransportError",
    "VirtualClock",
    "WaitTimeout",
    "WouldBlock",
    "action",
    "deserialize",
    "get_interface",
    "get_interface_from_graph",
    "interface_from_definition",
    "load_interfaces",
    "message_definition",
    "publisher",
    "run",
    "run_async",
    "serialize",
    "service",
    "subscription",
    "task",
    "timer",
    "type_hash",
    "type_name",
)
ERRORS = [
    n
    for n in EXPORTS
    if isinstance(getattr(aiorobo, n), type) and issubclass(getattr(aiorobo, n), BaseException)
]


def test_the_export_list_is_pinned() -> None:
    assert isinstance(aiorobo.__all__, tuple)
    assert aiorobo.__all__ == EXPORTS
    assert set(EXPORTS) <= set(dir(aiorobo))


def test_every_export_resolves_and_says_aiorobo_unless_its_module_is_public() -> None:
    for name in EXPORTS:
        value = getattr(aiorobo, name)
        module = value.__module__
        assert module == "aiorobo" or not any(p.startswith("_") for p in module.split(".")), (
            name,
            module,
        )
    assert repr(aiorobo.ServiceTimeout) == "<class 'aiorobo.ServiceTimeout'>"
    assert repr(aiorobo.Node) == "<class 'aiorobo.Node'>"
    assert aiorobo.run.__module__ == "aiorobo"


def test_an_unknown_name_is_an_attribute_error() -> None:
    with pytest.raises(AttributeError, match="no attribute 'Nope'"):
        _ = aiorobo.Nope  # type: ignore[attr-defined]


def test_public_enums_and_errors_pickle_by_their_public_name() -> None:
    assert pickle.loads(pickle.dumps(aiorobo.GoalState.ACCEPTED)) is aiorobo.GoalState.ACCEPTED
    error = pickle.loads(pickle.dumps(aiorobo.ServiceTimeout("late")))
    assert type(error) is aiorobo.ServiceTimeout and str(error) == "late"


def test_every_error_is_an_aiorobo_error_documented_in_the_tree() -> None:
    from aiorobo import _errors

    assert set(ERRORS) == set(_errors.__all__)
    doc = inspect.getdoc(_errors) or ""
    for name in ERRORS:
        assert issubclass(getattr(aiorobo, name), aiorobo.AioroboError), name
        assert f" {name} " in doc or f" {name}\n" in doc, f"{name} is not in the tree"


def test_the_error_tree() -> None:
    assert issubclass(aiorobo.ServiceTimeout, aiorobo.WaitTimeout)
    assert issubclass(aiorobo.WaitTimeout, TimeoutError)
    assert issubclass(aiorobo.WouldBlock, aiorobo.QoSError)
    for tool_error in (
        aiorobo.CliError,
        aiorobo.CliTimeout,
        aiorobo.TargetError,
        aiorobo.LaunchError,
        aiorobo.MessageInputError,
        aiorobo.GraphvizMissing,
    ):
        assert issubclass(tool_error, aiorobo.ToolError)
    assert issubclass(aiorobo.SealedMessageError, AttributeError)


def test_old_import_paths_of_moved_errors_still_work() -> None:
    from aiorobo.actions._fsm import InvalidTransition
    from aiorobo.args import ArgumentError
    from aiorobo.bag import BagError
    from aiorobo.cli._common import CliError, CliTimeout
    from aiorobo.codec import EncodeError
    from aiorobo.tools.graph_render import GraphvizMissing
    from aiorobo.tools.launch import LaunchError
    from aiorobo.tools.node_loader import TargetError
    from aiorobo.tools.yaml_messages import MessageInputError

    assert (InvalidTransition, ArgumentError, BagError, EncodeError) == (
        aiorobo.InvalidTransition,
        aiorobo.ArgumentError,
        aiorobo.BagError,
        aiorobo.EncodeError,
    )
    assert (CliError, CliTimeout, GraphvizMissing, LaunchError, TargetError) == (
        aiorobo.CliError,
        aiorobo.CliTimeout,
        aiorobo.GraphvizMissing,
        aiorobo.LaunchError,
        aiorobo.TargetError,
    )
    assert MessageInputError is aiorobo.MessageInputError


def test_importing_aiorobo_loads_no_runtime_module() -> None:
    code = "import sys, aiorobo; print(sorted(m for m in sys.modules if m.startswith('aiorobo')))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert eval(out.stdout) == ["aiorobo", "aiorobo._errors", "aiorobo.qos"]
