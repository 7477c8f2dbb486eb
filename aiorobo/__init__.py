"""aiorobo: an asyncio-native robotics framework, ROS 2 compatible.

Nodes talk through topics (publishers are async generators, subscriptions async iterators),
services (awaitable calls) and actions (async iterators of feedback, cancelled by task
cancellation), on anyio (asyncio or trio). Messages are pydantic models compiled from ROS 2
interface files, byte-for-byte CDR compatible with ROS 2.

Names are loaded on first use, so that ``import aiorobo`` stays fast. Every name here is the
public API (``__all__``); the modules behind them are private, and the public classes and
functions say ``aiorobo`` as their module (``repr(aiorobo.Node)`` is
``<class 'aiorobo.Node'>``).
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

from aiorobo._errors import Abort as Abort
from aiorobo._errors import AioroboError as AioroboError
from aiorobo._errors import ArgumentError as ArgumentError
from aiorobo._errors import BagError as BagError
from aiorobo._errors import Canceled as Canceled
from aiorobo._errors import CliError as CliError
from aiorobo._errors import CliTimeout as CliTimeout
from aiorobo._errors import ClosedError as ClosedError
from aiorobo._errors import DecodeError as DecodeError
from aiorobo._errors import EncodeError as EncodeError
from aiorobo._errors import GoalAborted as GoalAborted
from aiorobo._errors import GoalCanceled as GoalCanceled
from aiorobo._errors import GoalRejected as GoalRejected
from aiorobo._errors import GraphvizMissing as GraphvizMissing
from aiorobo._errors import InterfaceError as InterfaceError
from aiorobo._errors import InvalidLifecycleTransition as InvalidLifecycleTransition
from aiorobo._errors import InvalidNameError as InvalidNameError
from aiorobo._errors import InvalidTransition as InvalidTransition
from aiorobo._errors import LaunchError as LaunchError
from aiorobo._errors import LifecycleError as LifecycleError
from aiorobo._errors import LoopRunningError as LoopRunningError
from aiorobo._errors import MessageInputError as MessageInputError
from aiorobo._errors import NotStartedError as NotStartedError
from aiorobo._errors import ParameterError as ParameterError
from aiorobo._errors import QoSError as QoSError
from aiorobo._errors import SealedMessageError as SealedMessageError
from aiorobo._errors import ServiceError as ServiceError
from aiorobo._errors import ServiceTimeout as ServiceTimeout
from aiorobo._errors import ServiceUnavailable as ServiceUnavailable
from aiorobo._errors import TargetError as TargetError
from aiorobo._errors import ToolError as ToolError
from aiorobo._errors import TransitionFailed as TransitionFailed
from aiorobo._errors import TransitionInProgress as TransitionInProgress
from aiorobo._errors import TransportError as TransportError
from aiorobo._errors import WaitTimeout as WaitTimeout
from aiorobo._errors import WouldBlock as WouldBlock
from aiorobo.qos import Durability as Durability
from aiorobo.qos import History as History
from aiorobo.qos import Liveliness as Liveliness
from aiorobo.qos import Policy as Policy
from aiorobo.qos import QoS as QoS
from aiorobo.qos import Reliability as Reliability

if TYPE_CHECKING:
    from aiorobo._context import Context as Context
    from aiorobo._handlers import action as action
    from aiorobo._handlers import publisher as publisher
    from aiorobo._handlers import service as service
    from aiorobo._handlers import subscription as subscription
    from aiorobo._handlers import task as task
    from aiorobo._handlers import timer as timer
    from aiorobo._interface_from_graph import (
        get_interface_from_graph as get_interface_from_graph,
    )
    from aiorobo._message import Action as Action
    from aiorobo._message import Message as Message
    from aiorobo._message import Service as Service
    from aiorobo._node import Node as Node
    from aiorobo._publisher import Publisher as Publisher
    from aiorobo._registry import get_interface as get_interface
    from aiorobo._registry import interface_from_definition as interface_from_definition
    from aiorobo._registry import load_interfaces as load_interfaces
    from aiorobo._registry import message_definition as message_definition
    from aiorobo._registry import type_hash as type_hash
    from aiorobo._registry import type_name as type_name
    from aiorobo._run import run as run
    from aiorobo._run import run_async as run_async
    from aiorobo._service import Client as Client
    from aiorobo._service import ServiceServer as ServiceServer
    from aiorobo._service import ServiceType as ServiceType
    from aiorobo._subscription import GenericSubscription as GenericSubscription
    from aiorobo._subscription import RawMessage as RawMessage
    from aiorobo._subscription import Subscription as Subscription
    from aiorobo._subscription import SubscriptionStatistics as SubscriptionStatistics
    from aiorobo._timer import Timer as Timer
    from aiorobo.actions._client import ActionClient as ActionClient
    from aiorobo.actions._client import ActionType as ActionType
    from aiorobo.actions._client import ClientGoalHandle as ClientGoalHandle
    from aiorobo.actions._common import GoalPolicy as GoalPolicy
    from aiorobo.actions._fsm import GoalState as GoalState
    from aiorobo.actions._server import ActionServer as ActionServer
    from aiorobo.clock import Clock as Clock
    from aiorobo.clock import Rate as Rate
    from aiorobo.clock import VirtualClock as VirtualClock
    from aiorobo.codec import deserialize as deserialize
    from aiorobo.codec import serialize as serialize
    from aiorobo.events import DeadlineMissed as DeadlineMissed
    from aiorobo.events import IncompatibleQoS as IncompatibleQoS
    from aiorobo.events import IncompatibleType as IncompatibleType
    from aiorobo.events import LivelinessChanged as LivelinessChanged
    from aiorobo.events import LivelinessLost as LivelinessLost
    from aiorobo.events import Matched as Matched
    from aiorobo.events import MessageInfo as MessageInfo
    from aiorobo.lifecycle import LifecycleNode as LifecycleNode
    from aiorobo.params._services import RemoteParameters as RemoteParameters

__all__ = (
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

_LAZY: dict[str, str] = {
    "action": "aiorobo._handlers",
    "publisher": "aiorobo._handlers",
    "service": "aiorobo._handlers",
    "subscription": "aiorobo._handlers",
    "task": "aiorobo._handlers",
    "timer": "aiorobo._handlers",
    "Context": "aiorobo._context",
    "Action": "aiorobo._message",
    "Message": "aiorobo._message",
    "Service": "aiorobo._message",
    "Node": "aiorobo._node",
    "Publisher": "aiorobo._publisher",
    "get_interface": "aiorobo._registry",
    "get_interface_from_graph": "aiorobo._interface_from_graph",
    "interface_from_definition": "aiorobo._registry",
    "load_interfaces": "aiorobo._registry",
    "message_definition": "aiorobo._registry",
    "type_hash": "aiorobo._registry",
    "type_name": "aiorobo._registry",
    "run": "aiorobo._run",
    "run_async": "aiorobo._run",
    "Client": "aiorobo._service",
    "ServiceServer": "aiorobo._service",
    "ServiceType": "aiorobo._service",
    "GenericSubscription": "aiorobo._subscription",
    "RawMessage": "aiorobo._subscription",
    "Subscription": "aiorobo._subscription",
    "SubscriptionStatistics": "aiorobo._subscription",
    "Timer": "aiorobo._timer",
    "ActionClient": "aiorobo.actions._client",
    "ActionType": "aiorobo.actions._client",
    "ClientGoalHandle": "aiorobo.actions._client",
    "GoalPolicy": "aiorobo.actions._common",
    "GoalState": "aiorobo.actions._fsm",
    "ActionServer": "aiorobo.actions._server",
    "Clock": "aiorobo.clock",
    "Rate": "aiorobo.clock",
    "VirtualClock": "aiorobo.clock",
    "deserialize": "aiorobo.codec",
    "serialize": "aiorobo.codec",
    "LifecycleNode": "aiorobo.lifecycle",
    "RemoteParameters": "aiorobo.params._services",
    "DeadlineMissed": "aiorobo.events",
    "IncompatibleQoS": "aiorobo.events",
    "IncompatibleType": "aiorobo.events",
    "LivelinessChanged": "aiorobo.events",
    "LivelinessLost": "aiorobo.events",
    "Matched": "aiorobo.events",
    "MessageInfo": "aiorobo.events",
}


#: subpackages reachable as attributes after ``import aiorobo`` (loaded on first use)
_SUBMODULES = frozenset({"bag", "blocking", "convert", "filters", "lifecycle", "testing"})


def _as_public(value: Any) -> Any:
    """Name ``aiorobo`` as the module of a class or function from a private module."""
    module = getattr(value, "__module__", "")
    private = module.startswith("aiorobo.") and "._" in f".{module.removeprefix('aiorobo.')}"
    if private and (isinstance(value, type) or callable(value)):
        value.__module__ = __name__
    return value


for _name in __all__:
    if _name in globals():
        _as_public(globals()[_name])
del _name


def __getattr__(name: str) -> Any:
    if name in _SUBMODULES:
        return importlib.import_module(f"aiorobo.{name}")
    module = _LAZY.get(name)
    if module is None:
        raise AttributeError(f"module 'aiorobo' has no attribute {name!r}")
    value = _as_public(getattr(importlib.import_module(module), name))
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted({*globals(), *_LAZY, *_SUBMODULES})


__version__ = "0.1.0"
