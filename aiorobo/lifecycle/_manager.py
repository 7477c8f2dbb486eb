"""LifecycleManager: brings managed nodes up in order and down in reverse, as Nav2's
lifecycle_manager does.

``startup()`` configures every node in the given order, then activates every node in that
order; the first failure stops the bring-up with a :class:`~aiorobo.TransitionFailed` naming
the node, the transition and the reason. ``shutdown()`` deactivates, cleans up and shuts down
in reverse order; ``reset()`` deactivates and cleans up; ``pause()``/``resume()`` deactivate
and activate. Every transition is bounded by ``timeout``, and so is waiting for each node's
services. ``run()`` is the long-running form (``autostart``: start up at once; on
cancellation, shut down).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING

import anyio

from aiorobo._errors import LifecycleError, ServiceTimeout, ServiceUnavailable, TransitionFailed
from aiorobo.lifecycle._client import LifecycleClient
from aiorobo.lifecycle._fsm import State, Transition

if TYPE_CHECKING:
    from aiorobo._node import Node

__all__ = ["DEFAULT_TIMEOUT", "LifecycleManager"]

#: Seconds each transition (and each wait for a node's services) may take by default.
DEFAULT_TIMEOUT = 10.0

#: Which states a transition applies to during bring-up and bring-down (others are skipped).
_FROM: dict[Transition, tuple[State, ...]] = {
    Transition.CONFIGURE: (State.UNCONFIGURED,),
    Transition.ACTIVATE: (State.INACTIVE,),
    Transition.DEACTIVATE: (State.ACTIVE,),
    Transition.CLEANUP: (State.INACTIVE,),
    Transition.UNCONFIGURED_SHUTDOWN: (State.UNCONFIGURED, State.INACTIVE, State.ACTIVE),
}


#: During bring-up, the states in which a transition counts as already taken (any other state
#: that it does not apply to, Finalized for one, stops the bring-up).
_DONE: dict[Transition, tuple[State, ...]] = {
    Transition.CONFIGURE: (State.INACTIVE, State.ACTIVE),
    Transition.ACTIVATE: (State.ACTIVE,),
}


class LifecycleManager:
    """Manages ``nodes`` (fully qualified names, in bring-up order) through ``node``."""

    def __init__(
        self,
        node: Node,
        nodes: Sequence[str],
        *,
        autostart: bool = False,
        timeout: float = DEFAULT_TIMEOUT,
    ) -> None:
        if not nodes:
            raise ValueError("a lifecycle manager needs at least one node name")
        if not timeout > 0:
            raise ValueError(f"timeout must be a positive number of seconds, not {timeout!r}")
        self.node = node
        self.autostart = autostart
        self.timeout = timeout
        self.clients = [LifecycleClient(node, name) for name in nodes]

    @property
    def node_names(self) -> list[str]:
        """The managed nodes, in bring-up order."""
        return [client.name for client in self.clients]

    async def wait(self) -> None:
        """Wait for every node's services (each within ``timeout``)."""
        for client in self.clients:
            if not await client.wait(self.timeout):
                raise TransitionFailed(
                    f"bring-up stopped: node {client.name} did not offer its lifecycle services "
                    f"within {self.timeout:g} s",
                    node=client.name,
                )

    async def startup(self) -> None:
        """Configure every node in order, then activate every node in order."""
        await self.wait()
        await self._all(Transition.CONFIGURE, self.clients)
        await self._all(Transition.ACTIVATE, self.clients)
        self.node.logger.info("managed nodes are active: %s", ", ".join(self.node_names))

    async def shutdown(self) -> None:
        """Deactivate, clean up, then shut down every node, in reverse order."""
        backwards = list(reversed(self.clients))
        await self._all(Transition.DEACTIVATE, backwards)
        await self._all(Transition.CLEANUP, backwards)
        await self._all(Transition.UNCONFIGURED_SHUTDOWN, backwards)

    async def reset(self) -> None:
        """Deactivate, then clean up every node, in reverse order (back to Unconfigured)."""
        backwards = list(reversed(self.clients))
        await self._all(Transition.DEACTIVATE, backwards)
        await self._all(Transition.CLEANUP, backwards)

    async def pause(self) -> None:
        """Deactivate every node, in reverse order."""
        await self._all(Transition.DEACTIVATE, list(reversed(self.clients)))

    async def resume(self) -> None:
        """Activate every node, in order."""
        await self._all(Transition.ACTIVATE, self.clients)

    async def run(self) -> None:
        """Start up when ``autostart``; run until cancelled; then shut every node down
        (shielded, each transition within ``timeout``)."""
        try:
            if self.autostart:
                await self.startup()
            await anyio.sleep_forever()
        finally:
            with anyio.CancelScope(shield=True):
                try:
                    await self.shutdown()
                except LifecycleError as error:
                    self.node.logger.warning("bringing the managed nodes down: %s", error)

    async def _all(self, transition: Transition, clients: Sequence[LifecycleClient]) -> None:
        for client in clients:
            await self._one(transition, client)

    async def _one(self, transition: Transition, client: LifecycleClient) -> None:
        label = transition.label
        try:
            state = await client.state(timeout=self.timeout)
        except (ServiceTimeout, ServiceUnavailable) as error:
            raise self._stopped(client, label, f"no answer: {error}") from None
        if state not in _FROM[transition]:
            if state not in _DONE.get(transition, (state,)):
                raise self._stopped(client, label, f"the node is {state.label}", state.label)
            return
        self.node.logger.info("%s %s", label, client.name)
        key = "shutdown" if label == "shutdown" else transition
        try:
            await client.trigger(key, timeout=self.timeout)
        except (ServiceTimeout, ServiceUnavailable) as error:
            raise self._stopped(client, label, f"no answer: {error}") from None
        except TransitionFailed as failure:
            raise self._stopped(client, label, failure.reason, failure.state) from None
        except LifecycleError as error:
            raise self._stopped(client, label, str(error)) from None

    def _stopped(
        self, client: LifecycleClient, label: str, reason: str, state: str = ""
    ) -> TransitionFailed:
        self.node.logger.error("%s of %s failed: %s", label, client.name, reason)
        return TransitionFailed(
            f"stopped at {label} of {client.name}: {reason}", state=state, node=client.name
        )
