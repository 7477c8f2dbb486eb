"""Action clients: a goal is an async iterator of feedback with an awaitable result.

``async with client.send_goal(goal) as handle:`` sends the goal (raising GoalRejected),
``async for feedback in handle`` reads its feedback until it ends, ``await handle.result()``
returns the Result or raises GoalAborted / GoalCanceled (or ServiceUnavailable when the server
went away). Leaving the block before the goal ended, or cancelling the task, cancels the goal
on the server and waits (shielded, up to ``cancel_timeout``) until the server confirms it.
``handle = await client.send_goal(goal)`` is the block-less form: the goal runs until it ends
or ``await handle.cancel()``.
"""

from __future__ import annotations

import math
import os
from collections.abc import Generator
from types import TracebackType
from typing import TYPE_CHECKING, Any, Generic, Protocol, TypeVar

import anyio

from aiorobo._channel import Channel
from aiorobo._errors import (
    AioroboError,
    ClosedError,
    GoalAborted,
    GoalCanceled,
    GoalRejected,
    ServiceUnavailable,
    WouldBlock,
)
from aiorobo.actions._common import (
    STATUS_QOS,
    action_endpoints,
    goal_id_bytes,
    goal_id_text,
    rejection_reason,
    time_msg,
    time_ns,
)
from aiorobo.actions._fsm import GoalState

if TYPE_CHECKING:
    from aiorobo._supervisor import Supervisor

__all__ = ["ActionClient", "ActionType", "ClientGoalHandle", "SendGoal"]

A = TypeVar("A", covariant=True)
G_co = TypeVar("G_co", covariant=True)
F_co = TypeVar("F_co", covariant=True)
R_co = TypeVar("R_co", covariant=True)
G = TypeVar("G")
F = TypeVar("F")
R = TypeVar("R")

#: feedback messages kept per goal for a reader that falls behind (older ones are dropped)
FEEDBACK_DEPTH = 100
#: how long leaving a block waits for the server to confirm a cancel
DEFAULT_CANCEL_TIMEOUT = 5.0


class ActionType(Protocol[G_co, F_co, R_co]):
    """What the typing of an action client reads from an action type (every generated one,
    such as ``Fibonacci``): its Goal, Feedback and Result classes."""

    @property
    def Goal(self) -> type[G_co]:
        """The goal message class."""
        ...

    @property
    def Feedback(self) -> type[F_co]:
        """The feedback message class."""
        ...

    @property
    def Result(self) -> type[R_co]:
        """The result message class."""
        ...


class ClientGoalHandle(Generic[F, R]):
    """An accepted goal: ``async for feedback in handle``, ``await handle.result()``,
    ``handle.status``, ``await handle.cancel()`` (typed by the action's Feedback and Result:
    ``ClientGoalHandle[Fibonacci.Feedback, Fibonacci.Result]``)."""

    def __init__(self, client: ActionClient[Any], goal_id: Any, goal: Any) -> None:
        self.client = client
        self.goal_id = goal_id
        self.id = goal_id_bytes(goal_id)
        self.goal = goal
        self.stamp: Any = None
        self._status = GoalState.UNKNOWN
        self._feedback: Channel[F] = Channel(FEEDBACK_DEPTH)
        self._ended = anyio.Event()
        self._outcome: tuple[GoalState, R] | BaseException | None = None
        self._fetch_scope = anyio.CancelScope()

    @property
    def id_text(self) -> str:
        """The goal id in the usual 8-4-4-4-12 hex form."""
        return goal_id_text(self.id)

    @property
    def status(self) -> GoalState:
        """The goal's latest known state (from the status topic and the result)."""
        return self._status

    @property
    def done(self) -> bool:
        """True once the goal has ended (or its server went away)."""
        return self._ended.is_set()

    def _on_status(self, state: GoalState) -> None:
        if self._status.terminal or self._outcome is not None:
            return
        self._status = state
        if state.terminal:
            self.client._drain_feedback()
            self._feedback.close()

    def _finish(self, outcome: tuple[GoalState, R] | BaseException) -> None:
        if self._outcome is None:
            self._outcome = outcome
            if isinstance(outcome, tuple):
                self._status = outcome[0]
            elif not self._status.terminal:  # the server went away: the goal's fate is unknown
                self._status = GoalState.UNKNOWN
        self.client._drain_feedback()
        self._feedback.close()
        self._ended.set()

    async def _fetch_result(self) -> None:
        """Ask the server for the result (it answers when the goal ends)."""
        request = self.client.action_type.GetResult.Request(goal_id=self.goal_id)
        with self._fetch_scope:
            try:
                response = await self.client._get_result.call(request)
            except AioroboError as exc:
                self._finish(exc)
                return
            self._finish((GoalState(response.status), response.result))

    # -- feedback ----------------------------------------------------------------------------

    def __aiter__(self) -> ClientGoalHandle[F, R]:
        return self

    async def __anext__(self) -> F:
        try:
            return await self._feedback.get()
        except ClosedError:
            raise StopAsyncIteration from None

    # -- result and cancel -------------------------------------------------------------------

    async def result(self) -> R:
        """The goal's Result once it SUCCEEDED; raises GoalAborted or GoalCanceled (their
        ``.result`` holds the result sent), or ServiceUnavailable if the server went away."""
        await self._ended.wait()
        outcome = self._outcome
        if isinstance(outcome, BaseException):
            raise outcome
        assert outcome is not None
        state, result = outcome
        name = f"goal {goal_id_text(self.id)} of action {self.client.name}"
        if state is GoalState.SUCCEEDED:
            return result
        if state is GoalState.CANCELED:
            raise GoalCanceled(f"{name} was canceled", result)
        if state is GoalState.ABORTED:
            raise GoalAborted(f"{name} was aborted", result)
        raise ServiceUnavailable(f"{name} is unknown to the server (its result expired?)")

    async def cancel(self, timeout: float | None = None) -> Any:
        """Ask the server to cancel this goal; returns the ``CancelGoal.Response``
        (``return_code`` 0 when the server is canceling it)."""
        return await self.client.cancel_goals(goal_id=self.goal_id, timeout=timeout)

    async def wait(self) -> GoalState:
        """Wait until the goal has ended; its final state (UNKNOWN if the server went away)."""
        await self._ended.wait()
        return self._status

    def __repr__(self) -> str:
        return f"<ClientGoalHandle {goal_id_text(self.id)} {self._status.name}>"


class SendGoal(Generic[F, R]):
    """What ``client.send_goal(goal)`` returns: awaitable, or an ``async with`` block that
    cancels the goal if it has not ended when the block is left."""

    def __init__(self, client: ActionClient[Any], goal: Any, timeout: float | None) -> None:
        self._client = client
        self._goal = goal
        self._timeout = timeout
        self._handle: ClientGoalHandle[F, R] | None = None

    def __await__(self) -> Generator[Any, None, ClientGoalHandle[F, R]]:
        return self._client._send(self._goal, self._timeout).__await__()

    async def __aenter__(self) -> ClientGoalHandle[F, R]:
        self._handle = await self._client._send(self._goal, self._timeout)
        return self._handle

    async def __aexit__(
        self, exc_type: type[BaseException] | None, exc: BaseException | None, tb: TracebackType
    ) -> None:
        handle = self._handle
        if handle is None or handle.done or handle.status.terminal:
            return
        with anyio.CancelScope(shield=True):
            with anyio.move_on_after(self._client.cancel_timeout):
                try:
                    await handle.cancel()
                except AioroboError:
                    return
                await handle._ended.wait()


class ActionClient(Generic[A]):
    """Sends goals to one action (``node.create_action_client``); ``ActionClient[Fibonacci]``
    sends ``Fibonacci.Goal`` and its handles yield ``Fibonacci.Feedback`` and return a
    ``Fibonacci.Result``."""

    def __init__(
        self,
        owner: Supervisor,
        action_type: Any,
        name: str,
        *,
        cancel_timeout: float = DEFAULT_CANCEL_TIMEOUT,
    ) -> None:
        from aiorobo._msgs.action_msgs.msg import GoalStatusArray
        from aiorobo._msgs.action_msgs.srv import CancelGoal

        self.owner = owner
        self.action_type = action_type
        self.name = owner.resolve(name)
        self.cancel_timeout = cancel_timeout
        self._handles: dict[bytes, ClientGoalHandle[Any, Any]] = {}
        names = action_endpoints(self.name)
        self._send_goal = owner.create_client(action_type.SendGoal, names["send_goal"])
        self._cancel_goal = owner.create_client(CancelGoal, names["cancel_goal"])
        # a result request waits as long as the goal runs (rmw_zenoh: an unbounded query)
        self._get_result = owner.create_client(
            action_type.GetResult, names["get_result"], reply_timeout=math.inf
        )
        self._feedback = owner.create_subscription(
            action_type.FeedbackMessage, names["feedback"], qos=FEEDBACK_DEPTH
        )
        self._status = owner.create_subscription(GoalStatusArray, names["status"], qos=STATUS_QOS)
        owner.spawn(self._route_feedback, f"action client {self.name} feedback")
        owner.spawn(self._route_status, f"action client {self.name} status")

    async def _route_feedback(self) -> None:
        async for message in self._feedback:
            self._deliver_feedback(message)

    def _deliver_feedback(self, message: Any) -> None:
        handle = self._handles.get(goal_id_bytes(message.goal_id))
        if handle is not None and not handle._feedback.closed:
            handle._feedback.push(message.feedback)

    def _drain_feedback(self) -> None:
        """Route the feedback that arrived but was not routed yet (before a goal's feedback
        iterator ends: everything sent before the goal ended reaches it)."""
        if self._feedback.closed:
            return
        while True:
            try:
                message = self._feedback.receive_nowait()
            except WouldBlock:
                return
            self._deliver_feedback(message)

    async def _route_status(self) -> None:
        async for array in self._status:
            for status in array.status_list:
                handle = self._handles.get(goal_id_bytes(status.goal_info.goal_id))
                if handle is not None:
                    handle._on_status(GoalState(status.status))

    def server_is_ready(self) -> bool:
        """True when the action's three services have a server and its status and feedback
        topics a publisher, as rcl_action checks: a goal sent earlier could lose its first
        feedback."""
        return (
            all(
                c.service_is_ready() for c in (self._send_goal, self._cancel_goal, self._get_result)
            )
            and self._status.publisher_count > 0
            and self._feedback.publisher_count > 0
        )

    async def wait_for_server(self, timeout: float | None = None) -> bool:
        """Wait until the action server is there; False if not within ``timeout`` s."""
        with anyio.move_on_after(timeout):
            for client in (self._send_goal, self._cancel_goal, self._get_result):
                await client.wait_for_service()
            await self._status.wait_for_publishers()
            await self._feedback.wait_for_publishers()
            return True
        return False

    def send_goal(
        self: ActionClient[ActionType[G, F, R]], goal: G, *, timeout: float | None = None
    ) -> SendGoal[F, R]:
        """Send ``goal``: ``async with client.send_goal(goal) as handle`` or
        ``handle = await client.send_goal(goal)``. Raises GoalRejected if the server rejects
        it; ``timeout`` bounds the wait for the server's answer."""
        if not isinstance(goal, self.action_type.Goal):
            raise TypeError(
                f"action {self.name} takes a {self.action_type.Goal.__name__}, "
                f"not {type(goal).__name__}"
            )
        return SendGoal(self, goal, timeout)

    async def _send(self, goal: Any, timeout: float | None) -> ClientGoalHandle[Any, Any]:
        from aiorobo._msgs.unique_identifier_msgs.msg import UUID

        goal_id = UUID(uuid=os.urandom(16))
        handle: ClientGoalHandle[Any, Any] = ClientGoalHandle(self, goal_id, goal)
        self._handles[handle.id] = handle  # before sending: feedback may come before the reply
        request = self.action_type.SendGoal.Request(goal_id=goal_id, goal=goal)
        try:
            response = await self._send_goal.call(request, timeout=timeout)
        except BaseException as exc:
            del self._handles[handle.id]
            if isinstance(exc, anyio.get_cancelled_exc_class()) and self.owner.running:
                # the server may have accepted it just now: withdraw it in the background
                self.owner.spawn(
                    lambda: self._cancel_orphan(goal_id), f"action client {self.name} cancel"
                )
            raise
        if not response.accepted:
            del self._handles[handle.id]
            reason = rejection_reason(goal_id_bytes(goal_id))
            raise GoalRejected(
                f"action {self.name} rejected the goal {goal!r}: "
                + (reason or "the server gave no reason (see its log)"),
                reason=reason,
            )
        handle.stamp = response.stamp
        if handle._status is GoalState.UNKNOWN:
            handle._status = GoalState.ACCEPTED
        self.owner.spawn(
            lambda: self._follow(handle),
            f"action client {self.name} goal {goal_id_text(handle.id)}",
        )
        return handle

    async def _follow(self, handle: ClientGoalHandle[Any, Any]) -> None:
        try:
            await handle._fetch_result()
        finally:
            self._handles.pop(handle.id, None)
            if not handle.done:  # the node is closing
                handle._finish(ServiceUnavailable(f"the node of action client {self.name} closed"))

    async def _cancel_orphan(self, goal_id: Any) -> None:
        from aiorobo._msgs.action_msgs.srv import CancelGoal

        with anyio.move_on_after(self.cancel_timeout):
            for _ in range(10):
                try:
                    response = await self.cancel_goals(goal_id=goal_id)
                except AioroboError:
                    return
                if response.return_code != CancelGoal.Response.ERROR_UNKNOWN_GOAL_ID:
                    return
                await anyio.sleep(0.05)

    async def cancel_goals(
        self, *, goal_id: Any = None, stamp: Any = None, timeout: float | None = None
    ) -> Any:
        """Send a CancelGoal request, by rcl_action's rules: a goal id cancels that goal, a
        stamp (a ``Time``, or nanoseconds) every goal accepted at or before it, both together
        both sets, neither every goal. Returns the ``CancelGoal.Response``."""
        from aiorobo._msgs.action_msgs.msg import GoalInfo
        from aiorobo._msgs.action_msgs.srv import CancelGoal
        from aiorobo._msgs.unique_identifier_msgs.msg import UUID

        if isinstance(stamp, int):
            stamp = time_msg(stamp)
        info = GoalInfo(
            goal_id=goal_id if goal_id is not None else UUID(),
            stamp=stamp if stamp is not None else time_msg(0),
        )
        return await self._cancel_goal.call(CancelGoal.Request(goal_info=info), timeout=timeout)

    async def cancel_all_goals(self, timeout: float | None = None) -> Any:
        """Cancel every goal of the server (zero id, zero stamp)."""
        return await self.cancel_goals(timeout=timeout)

    async def cancel_goals_before(self, stamp: Any, timeout: float | None = None) -> Any:
        """Cancel every goal accepted at or before ``stamp`` (a ``Time`` or nanoseconds)."""
        if not isinstance(stamp, int) and time_ns(stamp) == 0:
            raise ValueError("a zero stamp would cancel every goal: use cancel_all_goals()")
        return await self.cancel_goals(stamp=stamp, timeout=timeout)

    def close(self) -> None:
        """Withdraw the action's clients and subscriptions (also done when the node closes)."""
        for endpoint in (
            self._send_goal,
            self._cancel_goal,
            self._get_result,
            self._feedback,
            self._status,
        ):
            endpoint.close()

    def __repr__(self) -> str:
        return f"<ActionClient {self.name} [{self.action_type.__ros_type__}]>"
