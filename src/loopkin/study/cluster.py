"""The Dask cluster a sweep runs on: the workers' settings (:data:`WORKER_CONFIG`, :data:`WORKER_MALLOC`, and
both as :data:`WORKER_ENVIRONMENT` for workers started by hand), a LocalCluster made with them
(:func:`local_cluster`), a client on a scheduler or on a new LocalCluster (:func:`connect`), and how an interrupted
sweep stops its own workers at once (:func:`kill_workers`, :func:`remove_worker_dirs`, :func:`close`).

dask and distributed (the ``study`` extra) are imported inside the functions that need them.
"""

from __future__ import annotations

import contextlib
import os
from collections.abc import Sequence
from typing import Any

from loopkin.errors import InvalidInput

#: How long to wait for a scheduler given by address.
CONNECT_TIMEOUT = "5s"
#: Dask settings for the workers of the LocalCluster :func:`local_cluster` starts. A worker runs its task on one
#: thread and its event loop on the main thread, and both need the GIL: every wake-up of the event loop takes the
#: GIL from the simulation and hands it back. By default a worker's loop wakes ~160 times a second while a task
#: runs: the statistical profiler every 10 ms (a dashboard feature; nobody looks at it in a sweep), the event-loop
#: latency tick every 20 ms and the memory monitor every 100 ms. Measured on one worker running the benchmark's
#: evaluations (``benchmarks/bench_study.py``, ~0.11 s each, load average 7-8): with the defaults its event loop
#: took 7-11 % of the simulation's CPU time and 60-80 thread switches per evaluation; with these settings 3 % and 4
#: (evaluations in one task), 6 % and 13 (one task each). Nothing else changes (the same numbers, bit for bit);
#: memory limits are still enforced, every second.
#:
#: The nanny also starts each worker with :data:`WORKER_MALLOC` in its environment.
WORKER_CONFIG: dict[str, Any] = {
    "distributed.worker.profile.enabled": False,
    "distributed.admin.tick.interval": "1s",
    "distributed.worker.memory.monitor-interval": "1s",
}
#: glibc's malloc settings for a worker process, read by glibc when the process starts. Dask's nanny starts its workers
#: with ``MALLOC_TRIM_THRESHOLD_=65536`` so that they hand freed memory back to the system as soon as 64 KiB at the
#: heap's top are free; that also fixes glibc's mmap threshold at 128 KiB, so every array over 128 KiB that an
#: evaluation makes (they hold thousands of samples: the simulated state alone, 12 columns, is 0.1-0.8 MB) is a fresh
#: mapping whose pages fault in again: 910-1 143 page faults per evaluation against 117, and 2.2-6.5 % more CPU time
#: (per-block medians 2-3 %; ``mallopt`` alternated per block in one process; README, Performance). These are the
#: ceilings glibc's own adaptive thresholds reach (mmap 32 MiB, trim twice that), so a worker keeps at most 64 MiB of
#: freed memory for reuse.
WORKER_MALLOC: dict[str, int] = {"MALLOC_MMAP_THRESHOLD_": 32 << 20, "MALLOC_TRIM_THRESHOLD_": 64 << 20}
_PRE_SPAWN = "distributed.nanny.pre-spawn-environ"


def _environment_name(key: str) -> str:
    return "DASK_" + key.upper().replace(".", "__").replace("-", "_")


#: :data:`WORKER_CONFIG` and :data:`WORKER_MALLOC` as environment variables, for ``dask worker`` processes you
#: start yourself (README). The malloc settings travel as one dict for the nanny's pre-spawn environment: Dask
#: lower-cases the names in ``DASK_...`` variables, and glibc's are upper case.
WORKER_ENVIRONMENT = {
    **{_environment_name(key): str(value) for key, value in WORKER_CONFIG.items()},
    _environment_name(_PRE_SPAWN): repr(WORKER_MALLOC),
}


def local_cluster(workers: int | None = None) -> Any:
    """A new ``distributed.LocalCluster`` of ``workers`` single-threaded worker processes (default one per core) on
    127.0.0.1, free ports, its workers configured with :data:`WORKER_CONFIG` and started with :data:`WORKER_MALLOC`."""
    import importlib
    import logging

    import dask

    distributed: Any = importlib.import_module("distributed")  # untyped package: treat as Any
    n = workers if workers is not None else len(os.sched_getaffinity(0))
    # The nannies take the configuration in force when they are made and hand it to the worker processes.
    with dask.config.set({**WORKER_CONFIG, **{f"{_PRE_SPAWN}.{name}": value for name, value in WORKER_MALLOC.items()}}):
        return distributed.LocalCluster(
            n_workers=n,
            threads_per_worker=1,
            processes=True,
            host="127.0.0.1",
            scheduler_port=0,
            dashboard_address="127.0.0.1:0",
            silence_logs=logging.WARNING,
        )


def connect(scheduler: str | None, workers: int | None) -> tuple[Any, Any]:
    """A dask Client on ``scheduler``, or on a new :func:`local_cluster` of ``workers`` processes."""
    import importlib

    Client: Any = importlib.import_module("distributed").Client  # untyped package: treat as Any
    if scheduler is not None:
        try:
            return Client(scheduler, timeout=CONNECT_TIMEOUT), None
        except (OSError, TimeoutError, ValueError, TypeError) as error:  # ValueError: not an address at all
            valid = "the address of a running dask scheduler, e.g. tcp://127.0.0.1:8786"
            reason = str(error).splitlines()[0] if str(error) else type(error).__name__
            raise InvalidInput("scheduler", f"cannot connect to {scheduler} ({reason})", valid) from None
    cluster = local_cluster(workers)
    return Client(cluster), cluster


def kill_workers(cluster: Any) -> list[str]:
    """SIGKILL the worker processes of our own LocalCluster, with distributed's logging silenced: an interrupted
    sweep then stops in ~0.1 s (measured 0.08 s to close, against 3.1 s waiting for the running evaluation, and
    no "ended with CancelledError" warnings). Their results are not wanted; the finished rows are on their way to
    disk. Returns the workers' scratch folders (:func:`remove_worker_dirs` once the cluster is closed)."""
    import logging
    import signal

    logging.getLogger("distributed").setLevel(logging.CRITICAL)
    folders = []
    for nanny in list(cluster.workers.values()):
        pid, folder = nanny.pid, nanny.worker_dir
        if folder:
            folders.append(str(folder))
        if pid:
            with contextlib.suppress(OSError):
                os.kill(pid, signal.SIGKILL)
    return folders


def remove_worker_dirs(folders: Sequence[str]) -> None:
    """Remove what killed workers leave in Dask's scratch space: their folder and its ``.dirlock`` file (a worker
    removes both itself when it closes; the next Dask start would purge them)."""
    import shutil

    for folder in folders:
        shutil.rmtree(folder, ignore_errors=True)
        with contextlib.suppress(OSError):
            os.unlink(folder + ".dirlock")


def close(client: Any, cluster: Any) -> None:
    """Close the ``client`` and ``cluster`` the sweep opened (either may be None)."""
    if client is not None:
        client.close()
    if cluster is not None:
        cluster.close()
