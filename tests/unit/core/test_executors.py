"""Executors: in this process, a process pool and a Dask cluster run a batch alike, in order,
and fail with the task's own error; a bad ``--workers``/``--scheduler`` is refused at once."""

from __future__ import annotations

import math
import socket
import threading
import time
from concurrent.futures import Future

import numpy as np
import pytest
from distributed import LocalCluster

from gcs_planner.errors import InputError
from gcs_planner.executors import InlineExecutor, open_executor, run_ordered
from gcs_planner.planning.experiment import Table1Settings, run_table1
from gcs_planner.progress import ProgressEvent

TINY_TABLE = Table1Settings(runs=3, iterations=20)


@pytest.fixture(scope="module")
def pool():
    with open_executor(2) as executor:
        yield executor


@pytest.fixture(scope="module")
def dask():
    with LocalCluster(n_workers=2, processes=False, threads_per_worker=1,
                      dashboard_address=None, host="127.0.0.1", protocol="tcp") as cluster, \
            open_executor(scheduler=cluster.scheduler_address) as executor:
        yield executor


@pytest.fixture(params=["inline", "pool", "dask"])
def executor(request):
    return InlineExecutor() if request.param == "inline" else request.getfixturevalue(
        request.param)


def _free_port() -> int:
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        return probe.getsockname()[1]


def test_results_come_in_the_order_of_the_items_not_of_completion(executor):
    items = [range(10_000_000), range(10), range(1000)]  # the first finishes last
    events = []
    assert run_ordered(executor, sum, items, progress=events.append, stage="sums") == [
        sum(r) for r in items]
    assert events == [ProgressEvent("sums", k, 3) for k in range(4)]


def test_a_failing_task_raises_its_own_error(executor):
    with pytest.raises(ValueError, match="math domain error"):
        run_ordered(executor, math.sqrt, [4.0, -1.0, 9.0])


def test_an_inline_task_runs_at_submit_and_its_future_keeps_the_error():
    executor = InlineExecutor()
    future: Future[float] = executor.submit(math.sqrt, -1.0)
    assert future.done() and isinstance(future.exception(), ValueError)
    assert executor.submit(math.sqrt, 9.0).result() == 3.0
    executor.shutdown()
    with pytest.raises(RuntimeError, match="after shutdown"):
        executor.submit(math.sqrt, 4.0)


def test_an_interrupt_stops_inline_tasks_not_yet_run():
    ran = []

    def task(k: int) -> int:
        ran.append(k)
        if k == 1:
            raise KeyboardInterrupt
        return k

    with pytest.raises(KeyboardInterrupt):
        run_ordered(InlineExecutor(), task, [0, 1, 2, 3])
    assert ran == [0, 1]


def test_an_interrupt_ends_the_pool_without_waiting_for_its_tasks():
    def interrupt(event: ProgressEvent) -> None:
        if event.done == 1:
            raise KeyboardInterrupt

    started = time.perf_counter()
    with pytest.raises(KeyboardInterrupt), open_executor(2) as executor:
        # 20 tasks of about 0.7 s each: 7 s if the pool waited for them
        run_ordered(executor, sum, [range(k, 30_000_000) for k in range(20)],
                    progress=interrupt)
    assert time.perf_counter() - started < 4.0


def test_one_worker_runs_here_without_a_pool():
    with open_executor(1) as executor:
        assert isinstance(executor, InlineExecutor)


def test_workers_and_scheduler_together_are_refused():
    with pytest.raises(InputError, match="--workers or --scheduler, not both"), \
            open_executor(workers=2, scheduler="tcp://127.0.0.1:8786"):
        pass


def test_zero_workers_are_refused():
    with pytest.raises(InputError, match="--workers.*>= 1"), open_executor(0):
        pass


@pytest.mark.parametrize("address", ["tcp://127.0.0.1:{port}", "127.0.0.1:{port}"])
def test_an_unreachable_scheduler_fails_at_once_naming_the_option(address):
    address = address.format(port=_free_port())
    started = time.perf_counter()
    with pytest.raises(InputError, match=r"'--scheduler'.*no Dask scheduler answered at "
                                         r"tcp://127\.0\.0\.1:\d+: Connection refused"), \
            open_executor(scheduler=address):
        pass
    assert time.perf_counter() - started < 1.0


def test_a_server_that_is_no_scheduler_is_refused_at_once():
    with socket.create_server(("127.0.0.1", 0)) as server:
        server.settimeout(5.0)

        def answer_like_a_web_server() -> None:
            for _ in range(2):  # the reachability probe, then the handshake
                connection, _ = server.accept()
                with connection:
                    connection.sendall(b"HTTP/1.1 400 Bad Request\r\n\r\n")

        thread = threading.Thread(target=answer_like_a_web_server)
        thread.start()
        started = time.perf_counter()
        try:
            with pytest.raises(InputError, match="'--scheduler'.* is not a Dask scheduler"), \
                    open_executor(scheduler=f"127.0.0.1:{server.getsockname()[1]}"):
                pass
        finally:
            thread.join(5.0)
    assert time.perf_counter() - started < 1.0


def test_a_malformed_scheduler_address_is_refused():
    with pytest.raises(InputError, match="not a Dask scheduler address"), \
            open_executor(scheduler="nonsense::"):
        pass


@pytest.fixture(scope="module")
def table_here():
    return run_table1(TINY_TABLE)


@pytest.mark.slow
def test_table1_is_the_same_bit_for_bit_on_every_executor(executor, table_here):
    here = table_here
    events = []
    there = run_table1(TINY_TABLE, executor=executor, progress=events.append)
    assert [(s.environment, s.algorithm) for s in there] == [
        (s.environment, s.algorithm) for s in here]
    for a, b in zip(here, there, strict=True):
        np.testing.assert_array_equal(a.costs, b.costs)
        np.testing.assert_array_equal(a.best_path, b.best_path)
        np.testing.assert_array_equal(a.mean_curve, b.mean_curve)
        assert a.breakdown == b.breakdown and a.feasible_rate == b.feasible_rate
    assert events[-1].done == events[-1].total


def test_table1_chunks_of_runs_equal_one_batch_of_them(pool):
    # runs 2 and 3 go to separate tasks: each run's seed must not depend on its chunk
    settings = Table1Settings(runs=5, iterations=30, environments=("complex",))
    for a, b in zip(run_table1(settings), run_table1(settings, executor=pool), strict=True):
        np.testing.assert_array_equal(a.costs, b.costs)
