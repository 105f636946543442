"""Where a sweep's jobs run: a local process pool over all cores or a Dask cluster, behind one
`Pool` that submits with stop signals held, waits in slices (`WAIT_SLICE`) so a stop or a
lost cluster is noticed, and ends its processes; a local pool's workers also end when the
parent dies without ending them (`die_with_parent`; a Dask LocalCluster's workers watch a
pipe to their nanny for the same, distributed's own); `check_scheduler` shakes hands with a
scheduler before any work (`ClusterError` says in one line what is wrong).
"""

from __future__ import annotations

import concurrent.futures as cf
import contextlib
import ctypes
import os
import signal
import sys
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass

from ..io.stops import stops_held
from ..safeio import short

WAIT_SLICE = 1.0
"""Seconds of one wait on running jobs: between two, a stop signal is handled and a cluster
that went away is noticed (`Pool.wait`); no result depends on it."""


class ClusterError(RuntimeError):
    """A Dask scheduler that cannot be used: it does not answer the handshake in time, answers
    something else, or went away during the run; the message says which, in one line."""


def scheduler_timeout() -> float:
    """Seconds a Dask scheduler has to answer: connection and handshake, and each later call.

    dask's own setting ``distributed.comm.timeouts.connect`` (30 s unless configured, e.g.
    ``DASK_DISTRIBUTED__COMM__TIMEOUTS__CONNECT=10s`` or a dask YAML file)."""
    import dask.config
    from dask.utils import parse_timedelta

    return float(parse_timedelta(dask.config.get("distributed.comm.timeouts.connect"), default="seconds"))


def check_scheduler(address: str, timeout: float | None = None) -> dict:
    """The identity of the Dask scheduler at `address`, asked with distributed's own RPC
    (connect, handshake, ``identity``), the whole exchange within `timeout` seconds
    (`scheduler_timeout` by default). Raises `ClusterError` for silence, garbage or anything
    that is not a scheduler. (distributed bounds its connect but not the read of the
    handshake's reply, so the bound here is around the whole exchange.)"""
    import asyncio

    from distributed.core import rpc

    timeout = scheduler_timeout() if timeout is None else timeout

    async def identity() -> dict:
        async with rpc(address, timeout=timeout) as scheduler:
            return await scheduler.identity()

    try:
        info = asyncio.run(asyncio.wait_for(identity(), timeout))
    except (TimeoutError, asyncio.TimeoutError):
        raise ClusterError(f"{address}: accepted the connection but no Dask scheduler answered the handshake "
                           f"within {timeout:g} s (distributed.comm.timeouts.connect)") from None
    except (Exception, MemoryError) as e:  # noqa: BLE001 - garbage may fail anywhere in the decoder
        raise ClusterError(f"{address}: not a Dask scheduler (the handshake failed: {type(e).__name__}: "
                           f"{' '.join(str(e).split())[:200]})") from None
    if not (isinstance(info, dict) and info.get("type") == "Scheduler"):
        raise ClusterError(f"{address}: answers, but is not a Dask scheduler (identity "
                           f"{str(info.get('type') if isinstance(info, dict) else type(info).__name__)[:80]})")
    return info


def check_address(address: str) -> dict:
    """The identity of the Dask scheduler at `address` (`check_scheduler`), refused first, at
    once, when the address is not ``tcp://HOST:PORT``, distributed is not installed or nothing
    accepts a connection there (distributed's connect would retry it until its time limit, 30 s
    by default). Raises `ClusterError`, whose one line names the address; every entry point
    that takes ``--scheduler`` checks it here before any work."""
    import socket
    from urllib.parse import urlsplit

    try:
        parts = urlsplit(address)
        host, port = parts.hostname, parts.port
    except ValueError:
        host = port = None
    if not host or parts.scheme != "tcp":
        raise ClusterError(f"{short(address)}: expected tcp://HOST:PORT")
    if port is None:
        raise ClusterError(f"{short(address)}: expected tcp://HOST:PORT (no port)")
    try:
        import distributed  # noqa: F401 - optional dependency: boxpush[cluster]
    except ImportError:
        raise ClusterError("needs the optional dependency distributed (pip install boxpush[cluster])") from None
    timeout = scheduler_timeout()
    try:
        socket.create_connection((host, port), timeout=timeout).close()
    except OSError as e:
        raise ClusterError(f"{address}: no Dask scheduler answers there within {timeout:g} s "
                           f"({e.strerror or type(e).__name__})") from None
    return check_scheduler(address, timeout)


PR_SET_PDEATHSIG = 1
"""Linux's prctl option (<linux/prctl.h>): the signal a process gets when its parent dies."""


def die_with_parent(parent: int) -> None:
    """End this (worker) process when process `parent` dies, however it dies (SIGKILL, an OOM
    kill, a CI timeout: no handler of the parent runs then, so the parent cannot end its
    workers itself). On Linux the kernel sends SIGKILL (``prctl(PR_SET_PDEATHSIG)``), and a
    parent already gone by then ends the worker at once; elsewhere (or where prctl cannot
    be called) a daemon thread looks every `WAIT_SLICE` s whether the parent is still its
    parent. The pool's workers are forked by the thread that runs the sweep, which lives
    as long as the pool (the death signal follows that thread)."""
    if sys.platform.startswith("linux"):
        with contextlib.suppress(OSError, AttributeError):
            if ctypes.CDLL(None, use_errno=True).prctl(PR_SET_PDEATHSIG, signal.SIGKILL, 0, 0, 0) == 0:
                if os.getppid() != parent:  # it died before the call
                    os._exit(1)
                return

    def watch() -> None:
        while os.getppid() == parent:
            time.sleep(WAIT_SLICE)
        os._exit(1)

    threading.Thread(target=watch, name="boxpush-parent-watch", daemon=True).start()


def _worker_start(parent: int) -> None:
    """Worker initializer: Ctrl-C is the parent's to handle (it stops the workers), so a worker
    does not print a traceback of its own; SIGTERM ends a worker at once (a forked worker
    would otherwise inherit the parent's stop handler and treat it as a failed job); the
    worker ends with its parent (`die_with_parent`)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGINT, signal.SIGTERM})  # blocked while it was forked
    die_with_parent(parent)


@dataclass
class Pool:
    """Where jobs run (`make_executor`): an executor, its slots, how to close it, and bounded waits."""

    executor: cf.Executor
    slots: int
    close: Callable[[bool], None]
    """close(interrupted): wait for the jobs, or (interrupted) drop the queued ones and end the running ones."""
    lost: Callable[[], str | None] = lambda: None
    """Why the cluster can no longer run jobs, or None."""

    def submit(self, fn, *args) -> cf.Future:
        """`executor.submit`, with SIGINT and SIGTERM held off meanwhile: the workers a local pool
        forks here are all registered before a stop can end them (a stop in the middle of a fork
        left an unregistered worker running on), and start with the signals blocked until
        `_worker_start` has set them."""
        with stops_held():
            return self.executor.submit(fn, *args)

    def wait(self, futures) -> set:
        """The futures that are done, waiting `WAIT_SLICE` s at a time: a stop signal is handled
        between two waits and a cluster gone is reported (`ClusterError`) instead of waited for."""
        while True:
            done, _ = cf.wait(futures, timeout=WAIT_SLICE, return_when=cf.FIRST_COMPLETED)
            if done:
                return done
            why = self.lost()
            if why:
                raise ClusterError(why)


def _end_processes(procs, timeout: float = 10.0) -> None:
    """Terminate the processes, wait for them (at most `timeout` s in all), kill those left."""
    for p in procs:
        with contextlib.suppress(OSError, ValueError, AttributeError):
            p.terminate()
    deadline = time.monotonic() + timeout
    for p in procs:
        with contextlib.suppress(OSError, ValueError, AttributeError):
            p.join(max(0.0, deadline - time.monotonic()))
            if p.is_alive():
                p.kill()
                p.join(1.0)


def _dask_pool(scheduler: str) -> Pool:
    from distributed import Client  # optional dependency: boxpush[cluster]

    timeout = scheduler_timeout()

    class BoundedClient(Client):
        def start(self, **kwargs):  # distributed's sync(callback_timeout=) bounds connect + handshake
            return super().start(callback_timeout=timeout, **kwargs)

    try:
        client = BoundedClient(scheduler, timeout=timeout, set_as_default=False)
        threads = sum(client.nthreads(callback_timeout=timeout).values())
    except (Exception, MemoryError) as e:  # noqa: BLE001 - silence or garbage, as in check_scheduler
        raise ClusterError(f"{scheduler}: the Dask scheduler did not answer in {timeout:g} s or answered "
                           f"something else ({type(e).__name__})") from None
    since: dict = {}

    def lost() -> str | None:
        if client.status == "running":
            since.clear()
            return None
        first = since.setdefault("t", time.monotonic())
        if client.status in ("closing", "closed") or time.monotonic() - first > 2 * timeout:
            return f"{scheduler}: the Dask scheduler went away during the run (client {client.status})"
        return None

    def close(interrupted: bool) -> None:
        with contextlib.suppress(Exception):  # a scheduler gone is not worth a traceback here
            client.close(timeout=timeout)

    return Pool(client.get_executor(), threads or 1, close, lost)


def make_executor(scheduler: str | None, workers: int | None) -> Pool:
    """Local processes (`workers`, default all cores) or a Dask cluster (`scheduler`)."""
    if scheduler:
        return _dask_pool(scheduler)
    n = workers or os.cpu_count() or 1
    pool = cf.ProcessPoolExecutor(max_workers=n, initializer=_worker_start, initargs=(os.getpid(),))

    def close(interrupted: bool) -> None:
        if not interrupted:
            pool.shutdown()
            return
        # stopped (Ctrl-C, SIGTERM): drop the queued jobs and end the running ones now
        procs = list((getattr(pool, "_processes", None) or {}).values())
        pool.shutdown(wait=False, cancel_futures=True)
        _end_processes(procs)

    return Pool(pool, n, close)
