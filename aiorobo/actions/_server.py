"""Action servers: goals executed by an async generator, following rcl_action.

``execute(goal)`` is an async generator: each ``Feedback`` it yields is published on the
feedback topic (never blocking it), and the one ``Result`` it finally yields ends the goal
SUCCEEDED. ``raise aiorobo.Abort(result)``, ending without a Result or raising anything else
ends it ABORTED. An accepted cancel request arrives as anyio cancellation at the generator's next
await; ``raise aiorobo.Canceled(partial)`` (or letting the cancellation propagate) ends it
CANCELED. Cleanup that must await in ``finally`` shields itself
(``with anyio.CancelScope(shield=True):``); the server waits up to ``cancel_grace`` seconds for
the generator to finish before it declares the goal CANCELED anyway.
"""

from __future__ import annotations

import contextlib
import inspect
from collections.abc import AsyncIterator, Callable
from typing import TYPE_CHECKING, Any

import anyio

from aiorobo._errors import Abort, Canceled, ClosedError, WouldBlock
from aiorobo.actions._common import (
    FEEDBACK_QOS,
    SERVICE_CONCURRENCY,
    STATUS_QOS,
    GoalPolicy,
    action_endpoints,
    goal_id_bytes,
    goal_id_text,
    note_rejection,
    time_msg,
    time_ns,
)
from aiorobo.actions._fsm import GoalEvent, GoalState
from aiorobo.actions._goals import CancelCode, GoalRecord, GoalTable

if TYPE_CHECKING:
    from aiorobo._supervisor import Supervisor

__all__ = ["DEFAULT_CANCEL_GRACE", "DEFAULT_RESULT_TIMEOUT", "ActionServer", "ServerGoal"]

#: How long results stay available after a goal ends (rcl_action's default: 15 minutes).
DEFAULT_RESULT_TIMEOUT = 900.0
#: How long a canceled goal's ``execute`` may take to finish before the goal ends CANCELED.
DEFAULT_CANCEL_GRACE = 2.0

Execute = Callable[[Any], AsyncIterator[Any]]
Decide = Callable[[Any], Any]


class ServerGoal(GoalRecord):
    """One goal as the server sees it: its table record (id, stamp, state) with the request,
    the result, and the scope it executes in."""

    def __init__(self, goal_id: Any, request: Any, stamp_ns: int) -> None:
        super().__init__(goal_id_bytes(goal_id), stamp_ns)
        self.uuid = goal_id
        self.request = request
        self.result: Any = None
        self.done = anyio.Event()
        self.scope: anyio.CancelScope | None = None

    def info(self) -> Any:
        """The goal's ``action_msgs/msg/GoalInfo``."""
        from aiorobo._msgs.action_msgs.msg import GoalInfo

        return GoalInfo(goal_id=self.uuid, stamp=time_msg(self.stamp_ns))

    def __repr__(self) -> str:
        return f"<ServerGoal {self.fsm.goal} {self.state.name}>"


class ActionServer:
    """Serves one action (``node.create_action_server`` / ``@node.action``).

    - ``accept(goal)``: sync or async, returns ``bool`` or ``(bool, reason)``; default: accept;
    - ``cancel(goal)``: sync or async, returns ``bool``; default: accept every cancel request;
    - ``policy``: a :class:`GoalPolicy` or its name (``"reject_while_busy"`` ...);
    - ``result_timeout``: seconds a result stays available after its goal ended (900);
    - ``cancel_grace``: seconds a canceled ``execute`` may take to finish (2).
    """

    def __init__(
        self,
        owner: Supervisor,
        action_type: Any,
        name: str,
        execute: Execute,
        *,
        accept: Decide | None = None,
        cancel: Decide | None = None,
        policy: GoalPolicy | str = GoalPolicy.PARALLEL,
        result_timeout: float = DEFAULT_RESULT_TIMEOUT,
        cancel_grace: float = DEFAULT_CANCEL_GRACE,
    ) -> None:
        if not inspect.isasyncgenfunction(execute):
            raise TypeError(
                f"an action's execute must be an async generator function (yield Feedback, "
                f"then one Result), not {execute!r}"
            )
        from aiorobo._msgs.action_msgs.msg import GoalStatusArray
        from aiorobo._msgs.action_msgs.srv import CancelGoal

        self.owner = owner
        self.action_type = action_type
        self.name = owner.resolve(name)
        self.execute = execute
        self.accept = accept
        self.cancel = cancel
        self.policy = GoalPolicy.of(policy)
        self.result_timeout = result_timeout
        self.cancel_grace = cancel_grace
        self.feedback_dropped = 0
        self._table: GoalTable[ServerGoal] = GoalTable(self.policy, result_timeout)
        self._turn = anyio.Lock()  # QUEUE and PREEMPT run one goal at a time
        self._result_type = action_type.Result
        self._feedback_type = action_type.Feedback
        names = action_endpoints(self.name)
        self._feedback = owner.create_publisher(
            action_type.FeedbackMessage, names["feedback"], qos=FEEDBACK_QOS
        )
        self._status = owner.create_publisher(GoalStatusArray, names["status"], qos=STATUS_QOS)
        self._services = [
            owner.create_service(
                action_type.SendGoal,
                names["send_goal"],
                self._handle_send_goal,
                concurrency=SERVICE_CONCURRENCY,
            ),
            owner.create_service(CancelGoal, names["cancel_goal"], self._handle_cancel_goal),
            owner.create_service(
                action_type.GetResult,
                names["get_result"],
                self._handle_get_result,
                concurrency=SERVICE_CONCURRENCY,
            ),
        ]

    # -- state -------------------------------------------------------------------------------

    @property
    def goals(self) -> list[ServerGoal]:
        """The goals the server knows (active ones and ended ones not yet expired)."""
        return self._table.goals

    @property
    def busy(self) -> bool:
        """True while some goal is active."""
        return self._table.busy

    def status_array(self) -> Any:
        """The ``action_msgs/msg/GoalStatusArray`` the status topic carries now."""
        from aiorobo._msgs.action_msgs.msg import GoalStatus, GoalStatusArray

        return GoalStatusArray(
            status_list=[
                GoalStatus(goal_info=g.info(), status=int(g.state)) for g in self._table.goals
            ]
        )

    def _publish_status(self) -> None:
        # closing, or a KEEP_ALL status reader is full: the next change is published
        with contextlib.suppress(ClosedError, WouldBlock):
            self._status.publish_nowait(self.status_array())

    def _apply(self, goal: ServerGoal, event: GoalEvent) -> None:
        goal.fsm.apply(event)
        self._publish_status()

    def _end(self, goal: ServerGoal, state: GoalState, result: Any) -> bool:
        """End ``goal`` in the terminal ``state`` with ``result``; False if it had ended."""
        if goal.fsm.terminal:
            return False
        if state is GoalState.CANCELED and goal.state is not GoalState.CANCELING:
            goal.fsm.apply(GoalEvent.CANCEL_GOAL)
        elif state is not GoalState.CANCELED and goal.state is GoalState.ACCEPTED:
            goal.fsm.apply(GoalEvent.EXECUTE)
        event = {
            GoalState.SUCCEEDED: GoalEvent.SUCCEED,
            GoalState.ABORTED: GoalEvent.ABORT,
            GoalState.CANCELED: GoalEvent.CANCELED,
        }[state]
        if result is None or not isinstance(result, self._result_type):
            if result is not None:
                self.owner.logger.error(
                    "action %s: goal %s ended with a %s instead of a %s; sending an empty result",
                    self.name,
                    goal.fsm.goal,
                    type(result).__name__,
                    self._result_type.__name__,
                )
            result = self._result_type()
        goal.result = result
        self._apply(goal, event)
        goal.done.set()
        self._table.end(goal, anyio.current_time())
        if self.owner.running:
            self.owner.spawn(self._expire, f"action {self.name} result of {goal.fsm.goal}")
        return True

    async def _expire(self) -> None:
        await anyio.sleep(self.result_timeout)
        if self._table.expire(anyio.current_time()):
            self._publish_status()

    # -- send_goal ---------------------------------------------------------------------------

    async def _handle_send_goal(self, request: Any) -> Any:
        response_type = self.action_type.SendGoal.Response
        goal_id = goal_id_bytes(request.goal_id)
        accepted, reason = await self._decide(request.goal, goal_id)
        if not accepted:
            note_rejection(goal_id, reason)
            self.owner.logger.info(
                "action %s rejected goal %s: %s", self.name, goal_id_text(goal_id), reason
            )
            return response_type(accepted=False)
        if goal_id in self._table:  # the same id arrived again while accept() ran
            return response_type(accepted=False)
        goal = ServerGoal(request.goal_id, request.goal, self.owner.ros_clock.now_ns())
        for preempted in self._table.admit(goal):
            self._request_cancel(preempted)
        self._publish_status()
        self.owner.spawn(lambda: self._run(goal), f"action {self.name} goal {goal.fsm.goal}")
        return response_type(accepted=True, stamp=time_msg(goal.stamp_ns))

    async def _decide(self, goal: Any, goal_id: bytes) -> tuple[bool, str]:
        refusal = self._table.refusal(goal_id)
        if refusal is not None:
            return False, refusal
        if self.accept is None:
            return True, ""
        verdict = self.accept(goal)
        if inspect.isawaitable(verdict):
            verdict = await verdict
        if isinstance(verdict, tuple):
            return bool(verdict[0]), str(verdict[1]) if len(verdict) > 1 else ""
        return bool(verdict), "the accept function said no"

    # -- running a goal ----------------------------------------------------------------------

    async def _run(self, goal: ServerGoal) -> None:
        serial = self._table.serial
        try:
            with anyio.CancelScope() as goal.scope:
                if goal.cancel_requested:
                    goal.scope.cancel()
                if serial:
                    async with self._turn:
                        await self._execute(goal)
                else:
                    await self._execute(goal)
            if goal.scope.cancelled_caught or goal.cancel_requested:
                self._end(goal, GoalState.CANCELED, None)
        finally:
            if not goal.fsm.terminal:  # the node is closing
                self._end(goal, GoalState.ABORTED, None)

    async def _execute(self, goal: ServerGoal) -> None:
        if goal.cancel_requested:
            return
        self._apply(goal, GoalEvent.EXECUTE)
        outcome, result = GoalState.ABORTED, None
        generator = self.execute(goal.request)
        try:
            outcome, result = await self._drive(goal, generator)
        except Abort as exc:
            result = exc.result
        except Canceled as exc:
            outcome, result = GoalState.CANCELED, exc.result
        except Exception:
            self.owner.logger.exception(
                "action %s: execute of goal %s raised; the goal is aborted",
                self.name,
                goal.fsm.goal,
            )
        finally:
            with anyio.CancelScope(shield=True):
                await generator.aclose()
        if not self._end(goal, outcome, result) and outcome is not GoalState.CANCELED:
            self.owner.logger.warning(
                "action %s: goal %s finished after its cancel grace period; its %s result "
                "was dropped",
                self.name,
                goal.fsm.goal,
                outcome.name,
            )

    async def _drive(
        self, goal: ServerGoal, generator: AsyncIterator[Any]
    ) -> tuple[GoalState, Any]:
        message_type = self.action_type.FeedbackMessage
        async for item in generator:
            if isinstance(item, self._result_type):
                return GoalState.SUCCEEDED, item
            if not isinstance(item, self._feedback_type):
                raise TypeError(
                    f"execute yielded a {type(item).__name__}: it yields "
                    f"{self._feedback_type.__name__} messages and then one "
                    f"{self._result_type.__name__}"
                )
            try:
                self._feedback.publish_nowait(message_type(goal_id=goal.uuid, feedback=item))
            except WouldBlock:
                self.feedback_dropped += 1
        self.owner.logger.error(
            "action %s: execute of goal %s ended without yielding a %s; the goal is aborted",
            self.name,
            goal.fsm.goal,
            self._result_type.__name__,
        )
        return GoalState.ABORTED, None

    # -- cancel_goal -------------------------------------------------------------------------

    def _request_cancel(self, goal: ServerGoal) -> None:
        """Move an active goal to CANCELING and cancel its execution."""
        if goal.cancel_requested or goal.fsm.terminal:
            return
        goal.cancel_requested = True
        self._apply(goal, GoalEvent.CANCEL_GOAL)
        if goal.scope is not None:
            goal.scope.cancel()
        self.owner.spawn(lambda: self._grace(goal), f"action {self.name} cancel of {goal.fsm.goal}")

    async def _grace(self, goal: ServerGoal) -> None:
        with anyio.move_on_after(self.cancel_grace):
            await goal.done.wait()
            return
        if self._end(goal, GoalState.CANCELED, None):
            self.owner.logger.warning(
                "action %s: goal %s ignored its cancellation for %.1f s; it is reported CANCELED",
                self.name,
                goal.fsm.goal,
                self.cancel_grace,
            )

    async def _handle_cancel_goal(self, request: Any) -> Any:
        from aiorobo._msgs.action_msgs.srv import CancelGoal

        info = request.goal_info
        plan = self._table.plan_cancel(goal_id_bytes(info.goal_id), time_ns(info.stamp))
        response = CancelGoal.Response
        if plan.code is not CancelCode.NONE:
            return response(return_code=int(plan.code))
        canceling: list[ServerGoal] = []
        for goal in plan.candidates:
            if goal.cancel_requested or await self._cancel_allowed(goal):
                canceling.append(goal)
        if plan.candidates and not canceling:
            return response(return_code=int(CancelCode.REJECTED))
        for goal in canceling:
            self._request_cancel(goal)
        return response(
            return_code=int(CancelCode.NONE),
            goals_canceling=[g.info() for g in canceling],
        )

    async def _cancel_allowed(self, goal: ServerGoal) -> bool:
        if self.cancel is None:
            return True
        verdict = self.cancel(goal.request)
        if inspect.isawaitable(verdict):
            verdict = await verdict
        return bool(verdict)

    # -- get_result --------------------------------------------------------------------------

    async def _handle_get_result(self, request: Any) -> Any:
        response_type = self.action_type.GetResult.Response
        goal = self._table.get(goal_id_bytes(request.goal_id))
        if goal is None:
            return response_type(status=int(GoalState.UNKNOWN))
        await goal.done.wait()
        return response_type(status=int(goal.state), result=goal.result)

    # -- lifetime ----------------------------------------------------------------------------

    def close(self) -> None:
        """Withdraw the action's services and topics (also done when the node closes)."""
        for service in self._services:
            service.close()
        self._feedback.close()
        self._status.close()

    def __repr__(self) -> str:
        return f"<ActionServer {self.name} [{self.action_type.__ros_type__}] {self.policy.value}>"
