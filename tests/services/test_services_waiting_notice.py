"""A call with no timeout to a service that has no server says so once in the log, then goes
through when a server appears."""

from __future__ import annotations

import logging
from typing import Any

import anyio
import pytest

import aiorobo._service
from aiorobo import Context, Node
from interfaces.example_interfaces.srv import AddTwoInts

pytestmark = pytest.mark.anyio


class _Notices(logging.Handler):
    def __init__(self) -> None:
        super().__init__()
        self.lines: list[str] = []
        self.seen = anyio.Event()

    def emit(self, record: logging.LogRecord) -> None:
        if "waiting for a server" in record.getMessage():
            self.lines.append(record.getMessage())
            self.seen.set()


async def test_call_without_timeout_logs_once_while_no_server(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    monkeypatch.setattr(aiorobo._service, "WAIT_NOTICE_S", 0.01)
    notices = _Notices()
    async with Context() as ctx, Node("caller", context=ctx) as caller:
        caller.logger.addHandler(notices)
        try:
            client = caller.create_client(AddTwoInts, "add_two_ints")
            answers: list[Any] = []
            answered = anyio.Event()
            async with anyio.create_task_group() as tg:

                async def call() -> None:
                    answers.append(await client.call(AddTwoInts.Request(a=1, b=2)))
                    answered.set()

                tg.start_soon(call)
                with anyio.fail_after(10):
                    await notices.seen.wait()
                async with Node("server", context=ctx) as server:

                    async def add(request: Any) -> Any:
                        return AddTwoInts.Response(sum=request.a + request.b)

                    server.create_service(AddTwoInts, "add_two_ints", add)
                    with anyio.fail_after(10):
                        await answered.wait()
        finally:
            caller.logger.removeHandler(notices)
    assert answers[0].sum == 3
    assert notices.lines == ["waiting for a server on /add_two_ints"]
