"""Managed (lifecycle) nodes: ROS 2's node state machine with async hooks.

- :class:`LifecycleNode`: a node that starts Unconfigured; hooks ``@node.on_configure``,
  ``on_activate``, ``on_deactivate``, ``on_cleanup``, ``on_shutdown``,
  ``on_error_processing`` (or methods of a subclass); the services and the topic of ROS 2's
  managed nodes; publishers, timers and publisher generators active only while Active.
- :func:`manage` / :class:`LifecycleClient`: drive any managed node (aiorobo or ROS 2)
  through those services; ``transitions()`` follows its events.
- :class:`LifecycleManager`: bring several nodes up in order, down in reverse (Nav2's
  lifecycle_manager).
- The pure state machine: :class:`State`, :class:`Transition`, :class:`Outcome`,
  :class:`Edge`, :data:`TRANSITIONS`, :func:`start`, :func:`finish`, :func:`available`.

Errors (importable from ``aiorobo``): ``TransitionFailed``, ``InvalidLifecycleTransition``,
``TransitionInProgress``, all ``LifecycleError``.
"""

from __future__ import annotations

from aiorobo._errors import (
    InvalidLifecycleTransition,
    LifecycleError,
    TransitionFailed,
    TransitionInProgress,
)
from aiorobo.lifecycle._client import LifecycleClient, LifecycleEvent, manage
from aiorobo.lifecycle._fsm import (
    HOOKS,
    TRANSITIONS,
    Edge,
    Outcome,
    State,
    Transition,
    available,
    find,
    finish,
    start,
)
from aiorobo.lifecycle._manager import LifecycleManager
from aiorobo.lifecycle._node import LifecycleNode
from aiorobo.lifecycle._publisher import LifecyclePublisher

__all__ = (
    "HOOKS",
    "TRANSITIONS",
    "Edge",
    "InvalidLifecycleTransition",
    "LifecycleClient",
    "LifecycleError",
    "LifecycleEvent",
    "LifecycleManager",
    "LifecycleNode",
    "LifecyclePublisher",
    "Outcome",
    "State",
    "Transition",
    "TransitionFailed",
    "TransitionInProgress",
    "available",
    "find",
    "finish",
    "manage",
    "start",
)
