"""ROS 2 actions: servers run goals as async generators, clients follow them as iterators.

The wire follows rcl_action: under ``<action>/_action/`` the services ``send_goal``,
``cancel_goal`` and ``get_result`` and the topics ``feedback`` and ``status`` (a transient-local
``GoalStatusArray`` published on every status change). See :mod:`aiorobo._action_server` and
:mod:`aiorobo._action_client`.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from aiorobo._action_client import ActionClient, ClientGoalHandle, SendGoal
from aiorobo._action_common import GoalPolicy
from aiorobo._action_fsm import GoalEvent, GoalState, InvalidTransition
from aiorobo._action_server import (
    DEFAULT_CANCEL_GRACE,
    DEFAULT_RESULT_TIMEOUT,
    ActionServer,
    Decide,
    Execute,
    ServerGoal,
)

if TYPE_CHECKING:
    from aiorobo._node import Node

__all__ = [
    "ActionClient",
    "ActionServer",
    "ClientGoalHandle",
    "GoalEvent",
    "GoalPolicy",
    "GoalState",
    "InvalidTransition",
    "SendGoal",
    "ServerGoal",
    "create_action_client",
    "create_action_server",
]


def create_action_server(
    node: Node,
    action_type: Any,
    name: str,
    execute: Execute,
    *,
    accept: Decide | None = None,
    cancel: Decide | None = None,
    policy: GoalPolicy | str = GoalPolicy.PARALLEL,
    result_timeout: float = DEFAULT_RESULT_TIMEOUT,
    cancel_grace: float = DEFAULT_CANCEL_GRACE,
) -> ActionServer:
    """Serve the action ``name`` of ``action_type`` on a running ``node`` with ``execute``."""
    node._require_running()
    return ActionServer(
        node,
        action_type,
        name,
        execute,
        accept=accept,
        cancel=cancel,
        policy=policy,
        result_timeout=result_timeout,
        cancel_grace=cancel_grace,
    )


def create_action_client(node: Node, action_type: Any, name: str) -> ActionClient:
    """A client of the action ``name`` of ``action_type`` on a running ``node``."""
    node._require_running()
    return ActionClient(node, action_type, name)
