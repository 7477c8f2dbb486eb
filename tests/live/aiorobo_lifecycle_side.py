"""The aiorobo half of the live lifecycle tests: ``python aiorobo_lifecycle_side.py ROLE``.

Roles: ``camera`` (a LifecycleNode ``/camera`` whose hooks print ``HOOK <name>``, for 150 s),
``client`` (drives ``/camera`` through configure, activate, deactivate, cleanup and
shutdown with :func:`aiorobo.lifecycle.manage`, printing each state reached, the node's
states and transitions as the services report them, and the transition events it received),
``refused`` (asks ``/camera`` for a transition not valid from its state and prints the error),
``manager`` (a :class:`LifecycleManager` brings ``/camera`` up, then down; prints the states).
It uses the environment's DDS settings (the namespace's loopback-only CYCLONEDDS_URI).
"""

from __future__ import annotations

import sys

import anyio

import aiorobo
from aiorobo import Context, Node
from aiorobo.lifecycle import LifecycleEvent, LifecycleManager, LifecycleNode, manage

WAIT = 30.0


async def camera(ctx: Context) -> None:
    async with LifecycleNode("camera", context=ctx) as node:
        for hook in ("configure", "activate", "deactivate", "cleanup", "shutdown"):

            async def report(name: str = hook) -> None:
                print("HOOK", name, flush=True)

            getattr(node, f"on_{hook}")(report)
        print("READY", flush=True)
        await anyio.sleep(150)


async def client(ctx: Context) -> None:
    async with Node("aiorobo_client", context=ctx) as node:
        cam = manage(node, "/camera")
        assert await cam.wait(WAIT), "no lifecycle services of /camera"
        events: list[LifecycleEvent] = []
        received = anyio.Event()

        async def follow() -> None:
            async for event in cam.transitions():
                events.append(event)
                if len(events) == 10:
                    received.set()

        async with anyio.create_task_group() as tg:
            tg.start_soon(follow)
            await anyio.sleep(1.0)  # discovery of the event subscription (DDS): best effort
            print("STATE", (await cam.state()).label, flush=True)
            print("STATES", [s.label for s in await cam.available_states()], flush=True)
            print("GRAPH", len(await cam.transition_graph()), flush=True)
            for step in (cam.configure, cam.activate, cam.deactivate, cam.cleanup):
                print("NOW", (await step()).label, flush=True)
                print("AVAILABLE", [e.transition.label for e in await cam.available_transitions()])
            print("NOW", (await cam.shutdown()).label, flush=True)
            with anyio.move_on_after(WAIT):
                await received.wait()
            tg.cancel_scope.cancel()
        for event in events:
            print("EVENT", event.transition.label, event.start.label, event.goal.label, flush=True)


async def refused(ctx: Context) -> None:
    async with Node("aiorobo_refused", context=ctx) as node:
        cam = manage(node, "/camera")
        assert await cam.wait(WAIT), "no lifecycle services of /camera"
        try:
            await cam.activate()
        except aiorobo.InvalidLifecycleTransition as error:
            print("REFUSED", type(error).__name__, error, flush=True)
        print("STATE", (await cam.state()).label, flush=True)


async def manager(ctx: Context) -> None:
    async with Node("aiorobo_manager", context=ctx) as node:
        lifecycle = LifecycleManager(node, ["/camera"], timeout=WAIT)
        await lifecycle.startup()
        print("UP", (await lifecycle.clients[0].state()).label, flush=True)
        await lifecycle.reset()
        print("RESET", (await lifecycle.clients[0].state()).label, flush=True)


async def main(role: str) -> None:
    roles = {"camera": camera, "client": client, "refused": refused, "manager": manager}
    async with Context("dds") as ctx:
        with anyio.fail_after(180):
            await roles[role](ctx)


if __name__ == "__main__":
    anyio.run(main, sys.argv[1])
