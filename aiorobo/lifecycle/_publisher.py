"""LifecyclePublisher: a publisher that delivers only while its managed node is Active."""

from __future__ import annotations

from typing import Any, TypeVar

from aiorobo._errors import ClosedError
from aiorobo._publisher import Publisher
from aiorobo.lifecycle._fsm import State

__all__ = ["LifecyclePublisher"]

M = TypeVar("M")


class LifecyclePublisher(Publisher[M]):
    """What ``create_publisher`` (and ``@node.publisher``) make on a managed node.

    While the node is not Active, a message given to :meth:`publish` or
    :meth:`publish_nowait` is dropped, counted in :attr:`dropped`, and one warning per
    inactive period is logged (as rclcpp's ``LifecyclePublisher`` does); it is not an error.
    """

    dropped: int = 0
    _warned: bool = False

    @property
    def is_activated(self) -> bool:
        """True while the node is Active (messages are delivered)."""
        return getattr(self.node, "state", None) is State.ACTIVE

    async def publish(self, msg: M) -> None:
        """Publish ``msg`` if the node is Active; drop it (and say so once) otherwise."""
        if self.is_activated:
            await super().publish(msg)
        else:
            self._drop()

    def publish_nowait(self, msg: M) -> None:
        """As :meth:`publish`, without waiting."""
        if self.is_activated:
            super().publish_nowait(msg)
        else:
            self._drop()

    def on_activate(self) -> None:
        """Called by the node when it becomes Active: the next drop is logged again."""
        self._warned = False

    def _drop(self) -> None:
        if self.closed:
            raise ClosedError(f"the publisher on {self.topic} is closed")
        self.dropped += 1
        if not self._warned:
            self._warned = True
            state: Any = getattr(self.node, "state", None)
            label = state.label if isinstance(state, State) else "?"
            self.node.logger.warning(
                "publisher on %s is not activated (node %s is %s): messages are dropped until "
                "it is active",
                self.topic,
                self.node.fqn,
                label,
            )
