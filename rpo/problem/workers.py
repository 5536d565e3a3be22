"""Where the tasks of a sweep run: in this process, on local worker processes, or on a Dask cluster.

A task is a module-level function and its (picklable) arguments. Every executor has the same small interface:
``submit(fn, *args, priority=0)`` returns a future, ``wait(futures, timeout)`` the set of those done,
``capacity`` how many tasks should run at once (``None``: submit every ready task, the cluster's scheduler
runs the highest ``priority`` first) and ``drain(progress, total)`` tells ``progress`` the steps the workers
reported with :func:`tick` since the last call (``ticks``: whether they do; a Dask worker does not).
The caller decides what is ready and in which order (:func:`rpo.problem.sweep._pipeline`).
"""

from __future__ import annotations

import asyncio
import ctypes
import logging
import multiprocessing
import os
import queue
import signal
import sys
import threading
import time
from concurrent.futures import FIRST_COMPLETED, CancelledError, Future, ProcessPoolExecutor
from concurrent.futures import wait as wait_futures
from contextlib import contextmanager

from rpo.errors import RpoError

__all__ = [
    "tick",
    "ClusterLost",
    "ClusterUnreachable",
    "InProcess",
    "LocalProcesses",
    "DaskCluster",
    "beside",
    "die_with_parent",
]

#: how long a Dask scheduler may take to answer the first connection [s]: a scheduler that is up answers in
#: milliseconds, a wrong host or port otherwise costs distributed's default of 30 s before "timed out"
CONNECT_TIMEOUT_S = 10.0

#: Linux prctl option: the signal a process gets when the thread that forked it ends
_PR_SET_PDEATHSIG = 1


class ClusterUnreachable(RpoError):
    """No Dask scheduler answers at the address given (exit 2: the address is the user's input)."""


class ClusterLost(RpoError):
    """The Dask scheduler (or the connection to it) went away while the sweep ran (exit 4).

    ``done`` and ``submitted`` count the tasks finished and handed to the cluster when it was lost.
    """

    exit_code = 4

    def __init__(self, address: str, done: int, submitted: int) -> None:
        self.address, self.done, self.submitted = address, done, submitted
        self.rows: list = []
        super().__init__(f"the Dask scheduler at {address} went away after {done} of {submitted} tasks")

    def tell(self, message: str) -> None:
        """Replace the message (the caller knows what the tasks were: points of a sweep, where they are kept)."""
        self.args = (message,)


#: state of this process as a worker (its tick queue)
_STATE: dict[str, object] = {}


def tick(n: int = 1) -> None:
    """Tell the parent that ``n`` steps of the running task are done (no-op where nobody listens)."""
    ticks = _STATE.get("ticks")
    if ticks is not None:
        ticks.put(n)  # type: ignore[attr-defined]


class _Told:
    """The ticks of tasks run in this process, told to ``progress`` at once."""

    def __init__(self, progress, total: int) -> None:
        self.progress, self.total = progress, total

    def put(self, n: int) -> None:
        self.progress(n, self.total)


class InProcess:
    """Run every task at once in this process (``submit`` returns a finished future)."""

    capacity = None
    ticks = True

    def __init__(self, progress, total: int) -> None:
        self._told = _Told(progress, total)

    def submit(self, fn, *args, priority: int = 0) -> Future:
        fut: Future = Future()
        previous = _STATE.get("ticks")
        _STATE["ticks"] = self._told
        try:
            fut.set_result(fn(*args))
        except Exception as e:  # noqa: BLE001 - the caller reads it from the future, as from a worker's
            fut.set_exception(e)
        finally:
            _STATE["ticks"] = previous
        return fut

    def wait(self, futures, timeout: float) -> set:
        return set(futures)

    def drain(self, progress, total: int, until: int = 0, timeout: float = 0.0) -> int:
        return 0

    def __enter__(self) -> InProcess:
        return self

    def __exit__(self, *exc) -> None:
        return None


def die_with_parent(parent: int) -> None:
    """End this process (SIGTERM) when the process ``parent`` ends, however it ends — also by SIGKILL.

    On Linux the kernel sends the signal (``prctl(PR_SET_PDEATHSIG)``); elsewhere a watchdog thread polls the
    parent PID once a second. A parent already gone when this is called ends the process at once.
    """
    if sys.platform.startswith("linux"):
        try:
            libc = ctypes.CDLL(None, use_errno=True)
            armed = libc.prctl(_PR_SET_PDEATHSIG, int(signal.SIGTERM), 0, 0, 0) == 0
        except (OSError, AttributeError):
            armed = False
        if armed:
            if os.getppid() != parent:  # the parent died before the signal was armed
                os.kill(os.getpid(), signal.SIGTERM)
            return

    def watch() -> None:
        while os.getppid() == parent:
            time.sleep(1.0)
        os.kill(os.getpid(), signal.SIGTERM)

    threading.Thread(target=watch, name="rpo-parent-watchdog", daemon=True).start()


def _beside_main(parent: int, report, fn, args: tuple) -> None:
    """In the process of :func:`beside`: the parent handles SIGINT and SIGHUP; die with it; send the parent
    ``fn``'s exception (or None), which the parent raises as its own."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    signal.signal(signal.SIGHUP, signal.SIG_DFL)
    die_with_parent(parent)
    try:
        fn(*args)
    except BaseException as e:  # noqa: BLE001 - every failure is the parent's to report
        try:
            report.send(e)
        except Exception:  # an exception that does not pickle: its type and text
            report.send(RpoError(f"{type(e).__name__}: {e}"))
        raise SystemExit(1) from None
    report.send(None)


@contextmanager
def beside(what: str, fn, *args):
    """Run ``fn(*args)`` in a forked process while the ``with`` block runs in this one (e.g. draw the figures
    while the table is written: two cores, half the wall time).

    ``fn``'s exception is raised here after the block, as if ``fn`` had run here; a process that ends without
    a word (killed) is an :class:`RpoError` naming ``what``.  When the block raises or is interrupted, also while
    waiting for the process, the process is ended first.  Off Linux, ``fn`` runs after the block, here (fork is
    not safe on macOS).
    """
    if not sys.platform.startswith("linux"):
        yield
        fn(*args)
        return
    ctx = multiprocessing.get_context("fork")
    receive, send = ctx.Pipe(duplex=False)
    proc = ctx.Process(target=_beside_main, args=(os.getpid(), send, fn, args), daemon=True)
    proc.start()
    send.close()
    try:
        yield
        try:
            outcome = receive.recv()
        except EOFError:  # the process ended without a word
            proc.join()
            outcome = RpoError(f"{what} failed in its process (exit code {proc.exitcode})")
        proc.join()
    except BaseException:  # the block failed, or an interrupt came, also while waiting
        proc.terminate()
        proc.join()
        raise
    finally:
        receive.close()
    if outcome is not None:
        raise outcome


def _worker_init(ticks, parent: int) -> None:
    """In a worker: ignore SIGINT (the parent handles it), let SIGTERM end the process, keep the tick queue,
    and die with the parent (:func:`die_with_parent`): a worker left under PID 1 would compute for nobody.

    Forked workers inherit the CLI's handlers, whose exceptions CasADi would swallow inside Ipopt callbacks.
    """
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    signal.signal(signal.SIGHUP, signal.SIG_DFL)
    die_with_parent(parent)
    _STATE["ticks"] = ticks


class LocalProcesses:
    """``workers`` local processes for a whole sweep (a context manager).

    The workers ignore SIGINT (a Ctrl-C reaches the whole process group, and CasADi would turn it into a failed
    point and go on); the parent handles it, and on any exception leaving the block ends them at once.
    ``capacity`` is the number of workers: the caller keeps the rest of its ready tasks and picks the next one
    as a worker comes free (a pool's own queue is first come, first served).
    """

    ticks = True

    def __init__(self, workers: int) -> None:
        self._ticks = multiprocessing.get_context().Queue()
        self.pool = ProcessPoolExecutor(
            max_workers=workers, initializer=_worker_init, initargs=(self._ticks, os.getpid())
        )
        self.capacity = workers

    def prebuild(self, fn, *args) -> None:
        """Run ``fn(*args)`` once per worker now, not waited for (e.g. building a cache while the parent works).

        With every worker idle each takes one; a failure is left to the tasks that need what it builds.
        """
        for _ in range(self.capacity):
            self.pool.submit(fn, *args)

    def submit(self, fn, *args, priority: int = 0) -> Future:
        return self.pool.submit(fn, *args)

    def wait(self, futures, timeout: float) -> set:
        return wait_futures(futures, timeout=timeout, return_when=FIRST_COMPLETED)[0]

    def drain(self, progress, total: int, until: int = 0, timeout: float = 0.0) -> int:
        """Tell ``progress`` the steps reported since the last call; returns how many.

        With ``until``, waits up to ``timeout`` [s] for that many (a worker's last tick may still be in its
        queue's feeder thread when its task's result has already arrived).
        """
        n = 0
        while True:
            try:
                k = self._ticks.get(timeout=timeout) if n < until else self._ticks.get_nowait()
            except queue.Empty:
                return n
            progress(k, total)
            n += k

    def __enter__(self) -> LocalProcesses:
        return self

    def __exit__(self, kind, value, traceback) -> None:
        if kind is None:
            self.pool.shutdown()
            return
        for proc in list((self.pool._processes or {}).values()):
            proc.terminate()
        self.pool.shutdown(wait=False, cancel_futures=True)


class DaskCluster:
    """An existing Dask cluster at ``address`` (``tcp://host:port``; dask.distributed), a context manager.

    Every ready task is submitted at once with its priority; the cluster's workers report no ticks, so the
    caller counts a task's steps when it finishes. A scheduler that does not answer within
    :data:`CONNECT_TIMEOUT_S` is :class:`ClusterUnreachable`; one lost later is :class:`ClusterLost` (from
    ``submit``, ``wait`` or a future's result), and distributed's own log lines about it are kept off stderr.
    """

    capacity = None
    ticks = False

    def __init__(self, address: str) -> None:
        from distributed import Client

        self.address, self.submitted, self.done = address, 0, 0
        self._log = logging.getLogger("distributed")
        self._level = self._log.level
        self._log.setLevel(logging.CRITICAL + 1)  # the lost connection is told once, by ClusterLost
        try:
            self.client = Client(address, timeout=CONNECT_TIMEOUT_S)
        except (OSError, TimeoutError, ValueError) as e:
            self._log.setLevel(self._level)
            raise ClusterUnreachable(
                f"--scheduler {address}: no Dask scheduler answers there within {CONNECT_TIMEOUT_S:g} s "
                f"({type(e).__name__}); start one (dask scheduler) or check the host and port"
            ) from None

    def _lost(self) -> ClusterLost:
        return ClusterLost(self.address, self.done, self.submitted)

    def submit(self, fn, *args, priority: int = 0):
        try:  # a client closed by the lost connection refuses with RuntimeError
            fut = self.client.submit(fn, *args, pure=False, priority=priority)
        except (OSError, CancelledError, asyncio.CancelledError, RuntimeError) as e:
            raise self._lost() from e
        self.submitted += 1
        return _DaskFuture(fut, self)

    def wait(self, futures, timeout: float) -> set:
        from distributed import wait as wait_dask

        by_inner = {f.inner: f for f in futures}
        try:
            done = wait_dask(list(by_inner), timeout=timeout, return_when="FIRST_COMPLETED").done
        except TimeoutError:
            return set()
        except (OSError, CancelledError, asyncio.CancelledError) as e:
            raise self._lost() from e
        lost = [f for f in done if f.status == "cancelled"]
        if lost:
            raise self._lost()
        return {by_inner[f] for f in done}

    def drain(self, progress, total: int, until: int = 0, timeout: float = 0.0) -> int:
        return 0

    def __enter__(self) -> DaskCluster:
        return self

    def __exit__(self, *exc) -> None:
        try:
            self.client.close(timeout=CONNECT_TIMEOUT_S)
        except (OSError, TimeoutError, CancelledError, asyncio.CancelledError, RuntimeError):
            pass  # a lost scheduler: nothing to close
        finally:
            self._log.setLevel(self._level)


class _DaskFuture:
    """A Dask future whose ``result()`` turns a lost cluster into :class:`ClusterLost` and counts finished tasks."""

    def __init__(self, inner, cluster: DaskCluster) -> None:
        self.inner, self.cluster = inner, cluster

    def result(self):
        try:
            value = self.inner.result()
        except (OSError, CancelledError, asyncio.CancelledError) as e:
            raise self.cluster._lost() from e
        self.cluster.done += 1
        return value
