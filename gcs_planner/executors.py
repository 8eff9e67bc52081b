"""Where batches run: in this process, a process pool over the local cores, or a Dask cluster.

Every batch (``batch.plan_requests``, ``experiment.run_table1``) takes any
``concurrent.futures.Executor``; each task carries its own seed, so results do not depend on
which executor, worker or order runs them. ``open_executor`` makes the three kinds from the
CLI's ``--workers N`` and ``--scheduler ADDRESS``; ``run_ordered`` maps a function over a
batch through one, results in the batch's order.
"""

from __future__ import annotations

import asyncio
import multiprocessing
import os
import signal
import socket
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import (
    Executor,
    Future,
    ProcessPoolExecutor,
    ThreadPoolExecutor,
    as_completed,
)
from contextlib import contextmanager
from typing import Any, ParamSpec, TypeVar

from gcs_planner.errors import InputError
from gcs_planner.progress import ProgressEvent, ProgressFn, report

__all__ = ["InlineExecutor", "open_executor", "run_ordered", "local_cores",
           "CONNECT_TIMEOUT_S", "DASK_PORT"]

T = TypeVar("T")
R = TypeVar("R")
P = ParamSpec("P")

CONNECT_TIMEOUT_S = 5.0  # a scheduler on the LAN answers in milliseconds
DASK_PORT = 8786  # the scheduler's default port, when ADDRESS gives none
_INSTALL_DASK = "pip install 'gcs-planner[dask]'"


class InlineExecutor(Executor):
    """Runs each task in this process when it is submitted: no pool to start, and the
    results are those of any other executor (every task is seeded by its own input).

    The returned future is already done; a task's exception is kept in it as a pool would
    keep it, while ``KeyboardInterrupt`` propagates from ``submit`` at once.
    """

    def __init__(self) -> None:
        self._shut_down = False

    def submit(self, fn: Callable[P, T], /, *args: P.args, **kwargs: P.kwargs) -> Future[T]:
        if self._shut_down:
            raise RuntimeError("cannot schedule new futures after shutdown")
        future: Future[T] = Future()
        future.set_running_or_notify_cancel()
        try:
            value = fn(*args, **kwargs)
        except Exception as err:  # the future carries it, as a pool's worker does
            future.set_exception(err)
        else:
            future.set_result(value)
        return future

    def shutdown(self, wait: bool = True, *, cancel_futures: bool = False) -> None:
        self._shut_down = True


def local_cores() -> int:
    """Cores this process may run on (its CPU affinity where the OS keeps one), at least 1."""
    if hasattr(os, "sched_getaffinity"):
        return max(1, len(os.sched_getaffinity(0)))
    return max(1, os.cpu_count() or 1)


@contextmanager
def open_executor(workers: int | None = None,
                  scheduler: str | None = None) -> Iterator[Executor]:
    """The executor for ``--workers``/``--scheduler``, closed (its workers ended) on exit.

    Parameters
    ----------
    workers : processes on this machine; None: ``local_cores()``. One (and no scheduler):
        an ``InlineExecutor``, which runs the tasks here without starting a pool. More: a
        ``ProcessPoolExecutor`` whose workers are started by forkserver (spawn where there
        is none), never forked from this process, which has threads (progress bars, MAVLink
        readers); they ignore Ctrl-C, which this process handles by ending them.
    scheduler : address of a Dask scheduler (``tcp://host:8786``): its cluster runs the
        tasks through ``distributed.Client(scheduler).get_executor()``.

    Raises
    ------
    InputError
        Both given, ``workers < 1``, Dask not installed, or no scheduler reachable at the
        address within ``CONNECT_TIMEOUT_S``.
    """
    if scheduler is not None:
        if workers is not None:
            raise InputError("give either --workers or --scheduler, not both",
                             field="--scheduler")
        with _dask_executor(scheduler) as executor:
            yield executor
        return
    count = local_cores() if workers is None else workers
    if count < 1:
        raise InputError(f"must be >= 1, got {count}", field="--workers")
    if count == 1:
        yield InlineExecutor()
        return
    with _process_pool(count) as pool:
        yield pool


@contextmanager
def _process_pool(workers: int) -> Iterator[ProcessPoolExecutor]:
    method = "forkserver" if "forkserver" in multiprocessing.get_all_start_methods() else "spawn"
    pool = ProcessPoolExecutor(max_workers=workers, mp_context=multiprocessing.get_context(method),
                               initializer=_ignore_interrupt)
    try:
        yield pool
    except BaseException:
        _end_now(pool)
        raise
    pool.shutdown(wait=True)


def _ignore_interrupt() -> None:
    """Workers leave Ctrl-C to the parent (a terminal sends it to the whole process group)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def _end_now(pool: ProcessPoolExecutor) -> None:
    """End the workers and cancel what has not started: neither a Ctrl-C nor a failed task
    waits for the tasks still running."""
    terminate = getattr(pool, "terminate_workers", None)  # Python >= 3.14
    if terminate is not None:
        terminate()
        return
    for process in list((getattr(pool, "_processes", None) or {}).values()):  # no public way
        process.terminate()
    # wait: the pool's thread finds its workers gone and closes its pipe now, not during
    # interpreter exit (where Python 3.11 may write to the closed pipe: "Bad file descriptor")
    pool.shutdown(wait=True, cancel_futures=True)


@contextmanager
def _dask_executor(address: str) -> Iterator[Executor]:
    try:
        from distributed import Client
    except ImportError:
        raise InputError(f"needs Dask: {_INSTALL_DASK}", field="--scheduler") from None
    address = _full_address(address)
    _probe(address)
    try:
        client = Client(address, timeout=CONNECT_TIMEOUT_S, set_as_default=False)
    except OSError as err:  # "Timed out trying to connect ...": gone since the probe
        raise InputError(f"no Dask scheduler answered at {address}: {err}",
                         field="--scheduler") from None
    try:
        executor = client.get_executor(pure=False)  # seeded tasks, no need to hash inputs
        try:
            yield executor
        except BaseException:
            executor.shutdown(wait=False)  # cancels the cluster's tasks
            raise
        executor.shutdown(wait=True)
    finally:
        client.close()


def _full_address(address: str) -> str:
    """``host``, ``host:port`` or ``scheme://host:port`` to ``scheme://host:port`` (tcp and
    port 8786 unless given)."""
    from distributed.comm.addressing import parse_address, parse_host_port, unparse_host_port

    try:
        scheme, location = parse_address(address)
        if scheme not in ("tcp", "tls"):
            return address
        return f"{scheme}://{unparse_host_port(*parse_host_port(location, DASK_PORT))}"
    except ValueError as err:
        raise InputError(f"not a Dask scheduler address: {err}", field="--scheduler") from None


def _probe(address: str) -> None:
    """Fail at once, not after the client's timeout, when nothing listens at a TCP address
    (the client retries until its timeout even on a refused connection), and cleanly when
    what answers is no scheduler (a failed ``Client`` hangs for 10 s when collected)."""
    from distributed.comm import connect
    from distributed.comm.addressing import get_address_host_port

    async def handshake() -> None:
        comm = await connect(address, timeout=CONNECT_TIMEOUT_S)
        await comm.close()

    try:
        if address.startswith("tcp://"):
            socket.create_connection(get_address_host_port(address),
                                     timeout=CONNECT_TIMEOUT_S).close()
        with ThreadPoolExecutor(1) as thread:  # its own event loop, even if one runs here
            thread.submit(asyncio.run, handshake()).result()
    except MemoryError:  # distributed read another server's first bytes as a frame length
        raise InputError(f"what answers at {address} is not a Dask scheduler",
                         field="--scheduler") from None
    except (OSError, ValueError) as err:
        reason = err.strerror if isinstance(err, OSError) and err.strerror else str(err)
        raise InputError(f"no Dask scheduler answered at {address}: {reason}",
                         field="--scheduler") from None


def run_ordered(executor: Executor, fn: Callable[[T], R], items: Sequence[T], *,
                progress: ProgressFn | None = None, stage: str = "batch") -> list[R]:
    """``fn(item)`` for every item through ``executor``, in the order of ``items``.

    ``fn`` must be picklable (a module-level function) for a process pool or a cluster.
    ``progress`` gets ``ProgressEvent(stage, done, total)``: 0 first, then one per finished
    task (at submit for an ``InlineExecutor``); a stop request is ignored, as a batch has no
    partial result.

    Raises
    ------
    The first exception a task raises (in the order they finish), after cancelling the
    tasks not started; ``KeyboardInterrupt`` likewise.
    """
    total = len(items)
    report(progress, ProgressEvent(stage, 0, total))
    futures: list[Future[R]] = []
    waiting: list[Future[R]] = []
    done = 0
    try:
        for item in items:
            future = executor.submit(fn, item)
            futures.append(future)
            if future.done():  # ran at submit: report it before running the next
                done = _settled(future, done, total, progress, stage)
            else:
                waiting.append(future)
        for future in as_completed(waiting):
            done = _settled(future, done, total, progress, stage)
    except BaseException:
        for future in futures:
            future.cancel()
        raise
    return [future.result() for future in futures]


def _settled(future: Future[Any], done: int, total: int, progress: ProgressFn | None,
             stage: str) -> int:
    future.result()  # raises the task's exception
    report(progress, ProgressEvent(stage, done + 1, total))
    return done + 1
