"""The dask side of a sweep (`inerter.analysis.sweep`): a local cluster of spawned workers,
a connection to one (or to a scheduler by address), and the command line's quiet dask."""

from __future__ import annotations

import asyncio
import contextlib
import os
import signal
import threading

from inerter.errors import InputError, exception_line

__all__ = ["CONNECT_TIMEOUT", "connect", "local_cluster", "quiet_dask"]

CONNECT_TIMEOUT = 5.0
"""How long to try to reach a scheduler given by address [s]."""


def local_cluster(*, workers: int | None = None, processes: bool = True):
    """A LocalCluster of `workers` (default: the usable cores) with one thread each.

    Processes are started by spawn (dask's default, kept): the compiled kernels' OpenMP
    threads do not survive a fork. Each worker's numba gets cores / workers threads, and
    glibc's own malloc trimming (not dask's aggressive MALLOC_TRIM_THRESHOLD_).
    """
    import dask
    from distributed import LocalCluster

    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (os.cpu_count() or 1)
    n = cores if workers is None else workers
    if dask.config.get("distributed.worker.multiprocessing-method") == "fork":
        raise InputError("dask config distributed.worker.multiprocessing-method = 'fork': sweeps need 'spawn' "
                         "(or 'forkserver'); the compiled kernels do not survive a fork")
    environ = dict(dask.config.get("distributed.nanny.pre-spawn-environ", {}))
    environ.setdefault("NUMBA_NUM_THREADS", str(max(1, cores // n)))
    # dask's MALLOC_TRIM_THRESHOLD_=65536 hands freed memory back to the OS at once: it slows
    # the kernels' many small numpy temporaries by half, and the workers hold little anyway
    environ.pop("MALLOC_TRIM_THRESHOLD_", None)
    # the nanny writes these into this process's own environment before it spawns, and
    # leaves them there: NUMBA_NUM_THREADS = 1 would then stop this process's next compiled
    # kernel ("Cannot set NUMBA_NUM_THREADS to a different value once the threads have been
    # launched"), so they are put back once the workers run
    before = {key: os.environ.get(key) for key in environ}
    # The workers are spawned with SIGINT ignored (a disposition they keep): a Ctrl-C reaches
    # the whole process group, and this process alone answers it, closing the cluster; the
    # workers' own KeyboardInterrupts printed some 40 lines of tracebacks and warnings.
    handler = signal.getsignal(signal.SIGINT) if threading.current_thread() is threading.main_thread() else None
    if handler is not None:
        signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        with dask.config.set({"distributed.nanny.pre-spawn-environ": environ}):
            return LocalCluster(n_workers=n, threads_per_worker=1, processes=processes,
                                dashboard_address="127.0.0.1:0")  # a free port: 8787 may be taken
    finally:
        if handler is not None:
            signal.signal(signal.SIGINT, handler)
        for key, value in before.items():
            if value is None:
                os.environ.pop(key, None)
            else:
                os.environ[key] = value


def connect(scheduler: str | None, workers: int | None):
    """(a dask Client, the LocalCluster it runs on or None): to the scheduler at the address
    `scheduler`, tried for CONNECT_TIMEOUT [s], or, for None, to a new `local_cluster` of
    `workers`. Raises InputError naming the scheduler when it cannot be reached."""
    from distributed import Client

    if scheduler is None:
        cluster = local_cluster(workers=workers)
        return Client(cluster, set_as_default=False), cluster
    try:
        # A bare connection first: a Client that fails to connect hangs for 10 s when it is
        # garbage-collected (its __del__ closes it with a timeout).
        if _plain_tcp(scheduler):
            asyncio.run(_probe(scheduler))
        return Client(scheduler, timeout=CONNECT_TIMEOUT, set_as_default=False), None
    except (OSError, TimeoutError, ValueError, TypeError) as exc:
        raise InputError(f"scheduler {scheduler!r}: cannot reach the scheduler: {exception_line(exc)}",
                         option="scheduler") from None


def _plain_tcp(address: str) -> bool:
    """A tcp address, and no event loop running here (asyncio.run would refuse)."""
    try:
        asyncio.get_running_loop()
    except RuntimeError:
        return address.partition("://")[0] == "tcp" if "://" in address else True
    return False


async def _probe(address: str) -> None:
    from distributed.comm import connect as open_comm

    comm = await open_comm(address, timeout=CONNECT_TIMEOUT)
    await comm.close()


@contextlib.contextmanager
def quiet_dask():
    """The command line's sweep without dask's chatter: its loggers (here and, through the
    environment they are spawned with, in the workers) at CRITICAL, and multiprocessing's
    resource tracker's warning of a semaphore the nanny leaves at exit ignored. The sweep's
    own line says what happened; dask's warnings after a result or a Ctrl-C said nothing a
    user could act on (at ERROR, a worker cut off by a Ctrl-C still logged a traceback of its
    lost connection, measured on a loaded machine; a case that fails is a row with its error)."""
    import logging

    import dask
    import distributed  # noqa: F401 (its import sets its loggers' levels: first, so that ours stay)

    logger = logging.getLogger("distributed")
    level = logger.level
    warnings_before = os.environ.get("PYTHONWARNINGS")
    quiet = "ignore::UserWarning:multiprocessing.resource_tracker"
    os.environ["PYTHONWARNINGS"] = quiet if not warnings_before else f"{warnings_before},{quiet}"
    environ = {**dask.config.get("distributed.nanny.pre-spawn-environ", {}), "DASK_LOGGING__DISTRIBUTED": "critical"}
    logger.setLevel(logging.CRITICAL)
    try:
        with dask.config.set({"distributed.nanny.pre-spawn-environ": environ}):
            yield
        logger.setLevel(level)  # (after an interrupt it stays: the cluster's shutdown logs on, as the command ends)
    finally:
        if warnings_before is None:
            os.environ.pop("PYTHONWARNINGS", None)
        else:
            os.environ["PYTHONWARNINGS"] = warnings_before
