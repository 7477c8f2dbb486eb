"""Services on the memory transport: calls, concurrency, errors, timeouts, withdrawal, graph."""

from __future__ import annotations

from typing import Any

import anyio
import pytest

from aiorobo import ClosedError, Context, Node, ServiceError, ServiceTimeout, ServiceUnavailable
from aiorobo.testing import wait_until
from interfaces.example_interfaces.srv import AddTwoInts
from interfaces.std_srvs.srv import Trigger

pytestmark = pytest.mark.anyio


def add(request: Any) -> Any:
    return AddTwoInts.Response(sum=request.a + request.b)


@pytest.mark.parametrize("transport", ["memory", "memory+cdr"])
async def test_add_two_ints_round_trip(transport: str) -> None:
    seen: list[Any] = []

    async def handler(request: Any) -> Any:
        seen.append(request)
        return AddTwoInts.Response(sum=request.a + request.b)

    async with (
        Context(transport=transport) as ctx,
        Node("server", context=ctx) as server,
        Node("client", context=ctx) as client,
    ):
        server.create_service(AddTwoInts, "add_two_ints", handler)
        cli = client.create_client(AddTwoInts, "add_two_ints")
        request = AddTwoInts.Request(a=2, b=3)
        response = await cli.call(request, timeout=1.0)
        assert isinstance(response, AddTwoInts.Response) and response.sum == 5
        # by reference (sealed) in memory, a decoded copy in memory+cdr
        assert (seen[0] is request) == (transport == "memory")
        assert seen[0] == request


async def test_declared_service_and_sync_handler() -> None:
    node = Node("server")

    @node.service(AddTwoInts, "add")
    async def handle(request):  # type: ignore[no-untyped-def]
        return AddTwoInts.Response(sum=request.a * 10 + request.b)

    assert handle.__name__ == "handle"
    async with node, Node("client") as client:
        cli = client.create_client(AddTwoInts, "/add")
        assert cli.service_is_ready()
        assert (await cli.call(AddTwoInts.Request(a=4, b=2))).sum == 42
        node.create_service(AddTwoInts, "sync_add", add)  # a plain function works too
        sync = client.create_client(AddTwoInts, "sync_add")
        assert (await sync.call(AddTwoInts.Request(a=1, b=1), timeout=1)).sum == 2


async def test_graph_lists_servers_and_clients() -> None:
    async with Node("server", namespace="/ns") as node:
        node.create_service(AddTwoInts, "add", add)
        node.create_client(AddTwoInts, "other")
        types = node.graph.service_names_and_types()
        assert types["/ns/add"] == ["example_interfaces/srv/AddTwoInts"]
        assert types["/ns/other"] == ["example_interfaces/srv/AddTwoInts"]
        assert "/ns/server/get_parameters" in types
        assert [e.node_fqn for e in node.graph.services("/ns/add")] == ["/ns/server"]


async def test_concurrency_limit_is_honoured() -> None:
    async with Node("server") as server, Node("client") as client:
        running = 0
        peak = 0

        async def slow(request: Any) -> Any:
            nonlocal running, peak
            running += 1
            peak = max(peak, running)
            await anyio.sleep(0.01)
            running -= 1
            return AddTwoInts.Response(sum=request.a)

        server.create_service(AddTwoInts, "slow", slow, concurrency=3, qos=50)
        cli = client.create_client(AddTwoInts, "slow")
        results: list[int] = []

        async def one(i: int) -> None:
            results.append((await cli.call(AddTwoInts.Request(a=i), timeout=5)).sum)

        async with anyio.create_task_group() as tg:
            for i in range(20):
                tg.start_soon(one, i)
        assert peak == 3
        assert sorted(results) == list(range(20))


async def test_full_queue_rejects_with_service_unavailable() -> None:
    async with Node("server") as server, Node("client") as client:
        release = anyio.Event()

        async def blocked(request: Any) -> Any:
            await release.wait()
            return AddTwoInts.Response(sum=1)

        srv = server.create_service(AddTwoInts, "busy", blocked, concurrency=2, qos=3)
        cli = client.create_client(AddTwoInts, "busy")
        outcomes: list[str] = []

        async def one() -> None:
            try:
                await cli.call(AddTwoInts.Request(), timeout=5)
                outcomes.append("ok")
            except ServiceUnavailable as error:
                assert "busy" in str(error)
                outcomes.append("busy")

        async with anyio.create_task_group() as tg:
            for _ in range(8):
                tg.start_soon(one)
            await wait_until(lambda: len(outcomes) >= 3)
            assert srv._state()["queued"] == 3 and srv._state()["running"] == 2
            release.set()
        assert sorted(outcomes) == ["busy"] * 3 + ["ok"] * 5
        assert srv.rejected == 3


async def test_many_concurrent_callers_get_their_own_replies() -> None:
    async with Node("server") as server, Node("client") as client:

        async def echo(request: Any) -> Any:
            await anyio.sleep(0.001 * (request.a % 5))
            return AddTwoInts.Response(sum=request.a + request.b)

        server.create_service(AddTwoInts, "echo", echo, concurrency=64, qos=1000)
        cli = client.create_client(AddTwoInts, "echo")
        got: dict[int, int] = {}

        async def one(i: int) -> None:
            got[i] = (await cli.call(AddTwoInts.Request(a=i, b=1000), timeout=5)).sum

        async with anyio.create_task_group() as tg:
            for i in range(500):
                tg.start_soon(one, i)
        assert got == {i: i + 1000 for i in range(500)}
        assert cli._state() == {"pending": 0}


async def test_server_node_closing_mid_call_fails_the_call_promptly() -> None:
    async with Node("client") as client:
        server = Node("server")
        started = anyio.Event()

        @server.service(AddTwoInts, "doomed")
        async def doomed(request):  # type: ignore[no-untyped-def]
            started.set()
            await anyio.sleep_forever()
            return AddTwoInts.Response()

        cli = client.create_client(AddTwoInts, "doomed")

        async def run_server_until_handler_starts() -> None:
            async with server:
                await started.wait()  # leaving the block closes the node mid-call

        async with anyio.create_task_group() as tg:
            tg.start_soon(run_server_until_handler_starts)
            assert await cli.wait_for_service(timeout=1)
            # fails with ServiceUnavailable, not the ServiceTimeout of a call left waiting
            with pytest.raises(ServiceUnavailable, match=r"shutting down|went away|closed"):
                await cli.call(AddTwoInts.Request(), timeout=60)
        assert not cli.service_is_ready()


async def test_server_closed_fails_queued_and_running_calls() -> None:
    async with Node("server") as server, Node("client") as client:
        srv = server.create_service(AddTwoInts, "s", lambda r: anyio.sleep_forever(), concurrency=1)
        cli = client.create_client(AddTwoInts, "s")
        errors: list[BaseException] = []

        async def one() -> None:
            try:
                await cli.call(AddTwoInts.Request(), timeout=10)
            except ServiceUnavailable as error:
                errors.append(error)

        async with anyio.create_task_group() as tg:
            tg.start_soon(one)
            tg.start_soon(one)
            await anyio.wait_all_tasks_blocked()  # one call runs, one is queued
            srv.close()
        assert len(errors) == 2
        with pytest.raises(ServiceUnavailable, match="no server"):
            await cli.call(AddTwoInts.Request(), timeout=0.01)


async def test_handler_error_reaches_the_caller_and_the_server_goes_on() -> None:
    async with Node("server") as server, Node("client") as client:
        calls = 0

        async def flaky(request: Any) -> Any:
            nonlocal calls
            calls += 1
            if calls == 1:
                raise ValueError("a must be positive")
            return AddTwoInts.Response(sum=7)

        server.create_service(AddTwoInts, "flaky", flaky)
        server.create_service(AddTwoInts, "wrong", lambda r: 3)
        cli = client.create_client(AddTwoInts, "flaky")
        with pytest.raises(ServiceError) as info:
            await cli.call(AddTwoInts.Request(), timeout=1)
        assert info.value.error_type == "ValueError"
        assert info.value.error_message == "a must be positive"
        assert info.value.service == "/flaky"
        assert (await cli.call(AddTwoInts.Request(), timeout=1)).sum == 7
        wrong = client.create_client(AddTwoInts, "wrong")
        with pytest.raises(ServiceError, match="returned int, not AddTwoInts_Response"):
            await wrong.call(AddTwoInts.Request(), timeout=1)


async def test_timeout_cancels_the_handler_on_the_server() -> None:
    async with Node("server") as server, Node("client") as client:
        cancelled = anyio.Event()
        started = anyio.Event()

        async def stuck(request: Any) -> Any:
            started.set()
            try:
                await anyio.sleep_forever()
            except anyio.get_cancelled_exc_class():
                cancelled.set()
                raise
            return AddTwoInts.Response()

        srv = server.create_service(AddTwoInts, "stuck", stuck)
        cli = client.create_client(AddTwoInts, "stuck")
        with pytest.raises(ServiceTimeout) as info:
            await cli.call(AddTwoInts.Request(), timeout=0.5)
        assert isinstance(info.value, TimeoutError)
        assert started.is_set()
        with anyio.fail_after(30):
            await cancelled.wait()
        assert srv._state()["running"] == 0


async def test_cancelling_the_caller_withdraws_the_request() -> None:
    async with Node("server") as server, Node("client") as client:
        cancelled = anyio.Event()
        started = anyio.Event()

        async def stuck(request: Any) -> Any:
            started.set()
            try:
                await anyio.sleep_forever()
            finally:
                cancelled.set()

        server.create_service(AddTwoInts, "stuck", stuck)
        cli = client.create_client(AddTwoInts, "stuck")
        async with anyio.create_task_group() as tg:
            tg.start_soon(cli.call, AddTwoInts.Request())
            await started.wait()
            tg.cancel_scope.cancel()
        with anyio.fail_after(1):
            await cancelled.wait()
        assert cli._state() == {"pending": 0}


async def test_a_withdrawn_request_lets_its_worker_serve_the_queued_ones() -> None:
    """One worker: the request it serves is withdrawn (its handler cancelled, or a handler
    that swallows the cancellation and returns); the requests queued behind it are served,
    and so are later ones."""
    async with Node("server") as server, Node("client") as client:
        started = anyio.Event()

        async def handler(request: Any) -> Any:
            if request.a < 0:  # stuck until cancelled; -2 swallows the cancellation
                started.set()
                try:
                    await anyio.sleep_forever()
                except anyio.get_cancelled_exc_class():
                    if request.a == -1:
                        raise
            return AddTwoInts.Response(sum=request.a + request.b)

        srv = server.create_service(AddTwoInts, "one", handler, concurrency=1)
        cli = client.create_client(AddTwoInts, "one")
        sums: list[int] = []

        async def queued(n: int) -> None:
            sums.append((await cli.call(AddTwoInts.Request(a=n, b=1), timeout=30)).sum)

        for stuck in (-1, -2):
            started = anyio.Event()
            sums.clear()
            async with anyio.create_task_group() as tg, anyio.create_task_group() as caller:
                caller.start_soon(cli.call, AddTwoInts.Request(a=stuck, b=0))
                await started.wait()
                tg.start_soon(queued, 1)
                tg.start_soon(queued, 2)
                await wait_until(lambda: srv._state()["queued"] == 2, timeout=30)
                caller.cancel_scope.cancel()  # withdraws the stuck request
            assert sorted(sums) == [2, 3]
            assert (await cli.call(AddTwoInts.Request(a=5, b=5), timeout=30)).sum == 10
            assert srv._state()["running"] == 0 and srv._state()["queued"] == 0


async def test_ten_thousand_timeouts_leave_no_state() -> None:
    async with Node("server") as server, Node("client") as client:
        starts = 0
        cancels = 0

        async def stuck(request: Any) -> Any:
            nonlocal starts, cancels
            starts += 1
            try:
                await anyio.sleep_forever()
            finally:
                cancels += 1

        srv = server.create_service(AddTwoInts, "stuck", stuck, concurrency=4)
        cli = client.create_client(AddTwoInts, "stuck")
        timeouts = 0
        for _ in range(10_000):
            try:
                await cli.call(AddTwoInts.Request(), timeout=0)
            except ServiceTimeout:
                timeouts += 1
        # and some that do reach the handler before timing out
        for _ in range(20):
            with pytest.raises(ServiceTimeout):
                await cli.call(AddTwoInts.Request(), timeout=0.002)
        await anyio.wait_all_tasks_blocked()  # the cancelled handlers have finished
        assert timeouts == 10_000
        assert starts >= 20 and cancels == starts
        assert cli._state() == {"pending": 0}
        state = srv._state()
        assert state["queued"] == 0 and state["running"] == 0
        assert srv._link.pending == {}  # type: ignore[attr-defined]
        assert state["workers"] <= 4


async def test_wrong_request_type_is_a_type_error() -> None:
    async with Node("n") as node:
        node.create_service(AddTwoInts, "add", add)
        cli = node.create_client(AddTwoInts, "add")
        with pytest.raises(TypeError, match="sends example_interfaces/srv/AddTwoInts_Request"):
            await cli.call(AddTwoInts.Response(sum=1), timeout=1)  # type: ignore[arg-type]
        with pytest.raises(TypeError, match="not a service type"):
            node.create_client(AddTwoInts.Request, "add")  # type: ignore[type-var]


async def test_wait_for_service_true_and_false() -> None:
    async with Node("n") as node:
        cli = node.create_client(AddTwoInts, "later")
        assert not cli.service_is_ready()
        assert await cli.wait_for_service(timeout=0.02) is False

        async def serve_later() -> None:
            await anyio.wait_all_tasks_blocked()  # the client is waiting
            node.create_service(AddTwoInts, "later", add)

        async with anyio.create_task_group() as tg:
            tg.start_soon(serve_later)
            assert await cli.wait_for_service(timeout=2) is True
        assert cli.service_is_ready()


async def test_call_before_the_server_exists_but_within_timeout() -> None:
    async with Node("n") as node:
        cli = node.create_client(AddTwoInts, "soon")
        with pytest.raises(ServiceUnavailable, match="no server"):
            await cli.call(AddTwoInts.Request(a=1, b=2), timeout=0.01)

        async def serve_later() -> None:
            await anyio.wait_all_tasks_blocked()  # the client is waiting
            node.create_service(AddTwoInts, "soon", add)

        async with anyio.create_task_group() as tg:
            tg.start_soon(serve_later)
            assert (await cli.call(AddTwoInts.Request(a=1, b=2), timeout=2)).sum == 3


async def test_mismatched_types_do_not_connect() -> None:
    async with Node("n") as node:
        node.create_service(Trigger, "t", lambda r: Trigger.Response(success=True))
        cli = node.create_client(AddTwoInts, "t")
        assert not cli.service_is_ready()
        assert cli.incompatible and cli.incompatible[0].remote.type_name == "std_srvs/srv/Trigger"  # type: ignore[union-attr]


async def test_closed_client_and_node_cleanup() -> None:
    async with Node("n") as node:
        node.create_service(AddTwoInts, "add", add)
        cli = node.create_client(AddTwoInts, "add")
        cli.close()
        with pytest.raises(ClosedError, match="closed"):
            await cli.call(AddTwoInts.Request())
        assert "/add" in node.graph.service_names_and_types()
        assert len(node.graph.services("/add")) == 1
