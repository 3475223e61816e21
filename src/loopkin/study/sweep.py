"""The tracking sweep on Dask: every (arm, radius, speed, stiffness) point evaluated on a ``dask.distributed``
cluster, finished rows written as they arrive.

Without a scheduler address :func:`run_sweep` starts a LocalCluster (:func:`local_cluster`: one worker process per
core, one thread each, on 127.0.0.1, with :data:`WORKER_CONFIG`); with one it connects to an existing cluster
(``dask scheduler`` + ``dask worker`` on any number of machines, each with loopkin installed): the same code path.
Tasks carry only parameters: a few consecutive :class:`StudyPoint` s and the :class:`StudySettings`; workers build
and cache their arm models (:func:`~loopkin.study.evaluate.cached_arm`). The points go out in batches, each one Dask
task (here "task" is Dask's word; elsewhere in loopkin it is the IK's tool task): the first batches hold one point
each, later ones as many as take about :data:`BATCH_SECONDS` at the cost the last points took (:func:`batch_size`),
so that Dask's cost per task stays a small share of the sweep's time. :data:`IN_FLIGHT` batches per worker thread
are kept submitted, new ones as others finish.

The folder holds ``study.json`` (the settings and the grid), ``table.parquet`` and ``table.csv`` (one row per
finished point, in grid order), rewritten atomically as rows arrive (at most every :data:`FLUSH_SECONDS`, and less
often once rewriting a long table would take more than :data:`FLUSH_SHARE` of the time) and at the end, so an
interrupted sweep (Ctrl-C) keeps every row that finished; ``resume=True`` evaluates only the missing points.

dask, distributed, pyarrow and tqdm (the ``study`` extra) are imported inside the functions that need them.
"""

from __future__ import annotations

import contextvars
import math
import time
from collections import deque
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from loopkin.budget import Budget
from loopkin.errors import InvalidInput, LoopkinError
from loopkin.inputs import renamed_keyword
from loopkin.study.cluster import (
    CONNECT_TIMEOUT,
    WORKER_CONFIG,
    WORKER_ENVIRONMENT,
    WORKER_MALLOC,
    close,
    connect,
    kill_workers,
    local_cluster,
    remove_worker_dirs,
)
from loopkin.study.evaluate import StudyPoint, StudySettings, evaluate
from loopkin.study.folder import (
    CSV_FILE,
    PARQUET_FILE,
    SETTINGS_FILE,
    check_budget,
    check_folder,
    check_kept,
    prepare_folder,
    read_table,
    write_table,
)

#: Names that lived here before the cluster (:mod:`loopkin.study.cluster`) and the folder's files
#: (:mod:`loopkin.study.folder`) had modules of their own; still importable from here.
__all__ = [
    "CONNECT_TIMEOUT",
    "CSV_FILE",
    "PARQUET_FILE",
    "SETTINGS_FILE",
    "WORKER_CONFIG",
    "WORKER_ENVIRONMENT",
    "WORKER_MALLOC",
    "check_folder",
    "local_cluster",
    "prepare_folder",
    "read_table",
    "write_table",
]
#: Finished rows are flushed to disk at most this often [s] (and always at the end or on interrupt).
FLUSH_SECONDS = 1.0
#: ... and at most this share of the time goes to rewriting the table (a long table is rewritten less often).
FLUSH_SHARE = 0.05
#: A batch (one Dask task) takes as many consecutive points as take about this long [s] (:func:`batch_size`).
#: Dask's cost per task (its messages between client, scheduler and worker; 1.4-3 ms of the worker's own CPU per
#: task, measured with trivial tasks) is then a small share: on the benchmark's cheap points (~0.1 s each, 1 worker,
#: 2 cores; README, Performance) one point per task took 1.17x (run C) and 1.15x (run D) the time of plain
#: processes, batched 1.11x and 1.09x.
BATCH_SECONDS = 1.0
#: The old name of :data:`BATCH_SECONDS` (kept one release).
TASK_SECONDS = BATCH_SECONDS
#: Batches kept submitted per worker thread: one running, one queued behind it, so a worker never waits for the
#: client to send the next.
IN_FLIGHT = 2
#: The cost of a point is estimated from this many most recently finished batches.
RECENT_BATCHES = 8


def grid_points(
    arms: Sequence[str], radii: Sequence[float], speeds: Sequence[float], stiffnesses: Sequence[float]
) -> list[StudyPoint]:
    """Every combination, in table order: arm, stiffness, speed, radius (radius varies fastest)."""
    return [
        StudyPoint(arm=a, radius=float(r), vmax=float(v), stiffness=float(k))
        for a in arms
        for k in stiffnesses
        for v in speeds
        for r in radii
    ]


def evaluate_points(points: Sequence[StudyPoint], settings: StudySettings) -> tuple[list[dict[str, Any]], float]:
    """One batch (one Dask task): the rows of ``points`` (:func:`~loopkin.study.evaluate.evaluate` each, in order)
    and the seconds they took.

    The points are evaluated in a new, empty :class:`contextvars.Context`. A Dask task runs in a copy of its
    worker's context, and numpy reads two context variables (its error state and its memory handler) on every
    ufunc call and every array it allocates; neither is set, so each read searches the context's hash trie and
    falls back to the default. In an empty context that search ends at once; in a worker's (two variables) it
    took 2.9-4.5 % more instructions per evaluation (callgrind, against a plain process), and 1-9 % more CPU time
    depending on the worker process (README, Performance). The rows are the same either way."""
    start = time.perf_counter()
    rows = contextvars.Context().run(lambda: [evaluate(p, settings) for p in points])
    return rows, time.perf_counter() - start


@renamed_keyword("task_seconds", "batch_seconds")
def batch_size(
    seconds_per_point: float | None, remaining: int, slots: int, batch_seconds: float = BATCH_SECONDS
) -> int:
    """How many of the ``remaining`` points the next batch takes: as many as take ``batch_seconds`` at
    ``seconds_per_point`` (at least 1; 1 while no point has been timed, or with ``batch_seconds`` 0), but no more
    than an even share of them over the ``slots`` batches in flight, so that the last batches end together
    (``task_seconds=``: the old spelling, one release)."""
    if seconds_per_point is None or batch_seconds <= 0:
        return 1
    by_time = max(1, int(batch_seconds / max(seconds_per_point, 1e-9)))
    return max(1, min(by_time, math.ceil(remaining / max(slots, 1))))


@dataclass(frozen=True)
class SweepResult:
    """What :func:`run_sweep` did: every row now in the table (grid order), how many it evaluated and skipped."""

    folder: Path
    rows: tuple[dict[str, Any], ...]
    evaluated: int
    skipped: int
    seconds: float


@renamed_keyword("task_seconds", "batch_seconds")
def run_sweep(
    points: Sequence[StudyPoint],
    folder: Path,
    settings: StudySettings | None = None,
    *,
    scheduler: str | None = None,
    workers: int | None = None,
    resume: bool = False,
    progress: bool = True,
    on_row: Callable[[dict[str, Any]], None] | None = None,
    client: Any = None,
    batch_seconds: float = BATCH_SECONDS,
    budget: Budget | None = None,
    on_start: Callable[[int], None] | None = None,
) -> SweepResult:
    """Evaluate ``points`` on Dask into ``folder`` (module docstring). ``workers``: LocalCluster size (default one
    per core; ignored with ``scheduler``). ``on_row`` is called with each finished row (after it is stored).
    ``client``: an open dask Client to use instead (left open; the benchmarks time sweeps without start-up).
    ``batch_seconds``: the work per batch :func:`batch_size` aims at (0: one point per batch; ``task_seconds``, its old
    spelling, one release). ``budget``: the memory
    budget (:func:`~loopkin.study.folder.check_budget`, checked first); ``on_start`` is called with the number of
    points to evaluate once every check passed, the cluster answered and the folder is ready (a front end's banner).

    With ``resume``, a grid that leaves out finished rows of the folder is refused
    (:func:`~loopkin.study.folder.check_kept`); one that adds points is merged.

    On KeyboardInterrupt the pending batches are cancelled, the finished rows written, and the interrupt re-raised.
    """
    import importlib

    from tqdm import tqdm

    as_completed: Any = importlib.import_module("distributed").as_completed

    folder = Path(folder)
    settings = StudySettings() if settings is None else settings
    if len({p.key for p in points}) != len(points):
        raise InvalidInput("points", "the grid has repeated points", "distinct (arm, radius, vmax, stiffness)")
    check_budget(
        sorted({p.arm for p in points}),
        sorted({p.radius for p in points}),
        sorted({p.vmax for p in points}),
        len({p.stiffness for p in points}),
        settings,
        workers=None if client is not None else workers,
        scheduler=scheduler if client is None else "client",
        budget=budget,
    )
    check_folder(folder, settings, resume=resume)
    kept = read_table(folder) if resume else []
    check_kept(folder, kept, points)
    done = {_key(row): row for row in kept}
    todo = [p for p in points if p.key not in done]
    order = {p.key: i for i, p in enumerate(points)}
    start = time.perf_counter()
    own, cluster = client is None, None
    if own:  # connect before writing anything: an unreachable scheduler leaves no folder behind
        client, cluster = connect(scheduler, workers) if todo else (None, None)
    try:
        prepare_folder(folder, settings, points, resume=resume)
    except LoopkinError:
        close(client if own else None, cluster)
        raise
    if on_start is not None:
        on_start(len(todo))

    def flush() -> float:
        """Rewrite the table; returns how long that took [s]."""
        began = time.perf_counter()
        write_table(folder, sorted(done.values(), key=lambda row: order[_key(row)]))
        return time.perf_counter() - began

    futures: list[Any] = []
    killed: list[str] = []
    pending = deque(todo)
    recent: deque[tuple[int, float]] = deque(maxlen=RECENT_BATCHES)  # (points, seconds) of the last finished batches
    finished = as_completed() if client is not None else None  # as_completed() needs a client

    def submit() -> None:
        """Top the batches in flight up to IN_FLIGHT per worker thread (the cluster's size read each time: workers
        may join or leave a running cluster)."""
        assert finished is not None
        slots = IN_FLIGHT * max(1, sum(client.nthreads().values()))
        per_point = sum(s for _, s in recent) / sum(n for n, _ in recent) if recent else None
        while pending and finished.count() < slots:
            chunk = [pending.popleft() for _ in range(batch_size(per_point, len(pending), slots, batch_seconds))]
            key = f"loopkin-study-{chunk[0].key}+{len(chunk)}"
            futures.append(client.submit(evaluate_points, chunk, settings, key=key, pure=False))
            finished.add(futures[-1])

    try:
        if client is not None and finished is not None:
            submit()
            last, wait = time.perf_counter(), FLUSH_SECONDS
            bar = tqdm(total=len(todo), desc="study tracking", unit="run", disable=not progress)
            with bar:
                # Finished futures in batches, each gathered here: an error while gathering (a task's own, or the
                # connection's) is raised in this thread. Not ``as_completed(..., with_results=True)``: it gathers
                # inside the event loop, and a gather that raises anything but CancelledError there is lost, so
                # the iteration waits for ever (dask/distributed#7331; seen here once in bench_study.py, a
                # tornado write AssertionError, and the sweep hung with the worker idle).
                for batch in finished.batches():
                    results = client.gather(batch)
                    for future, (rows, seconds) in zip(batch, results, strict=True):
                        future.release()
                        recent.append((len(rows), seconds))
                    submit()
                    for rows, _ in results:
                        for row in rows:
                            done[_key(row)] = row
                            bar.update(1)
                            if on_row is not None:
                                on_row(row)
                    if time.perf_counter() - last >= wait:
                        wait = max(FLUSH_SECONDS, flush() / FLUSH_SHARE)
                        last = time.perf_counter()
    except KeyboardInterrupt:
        if own and cluster is not None:
            killed = kill_workers(cluster)  # before the cancel: a graceful close would wait for the running task
        if client is not None:
            client.cancel(futures)
        raise
    finally:
        flush()
        close(client if own else None, cluster)
        remove_worker_dirs(killed)
    rows = tuple(sorted(done.values(), key=lambda row: order[_key(row)]))
    return SweepResult(
        folder=folder,
        rows=rows,
        evaluated=len(todo),
        skipped=len(points) - len(todo),
        seconds=time.perf_counter() - start,
    )


def _key(row: dict[str, Any]) -> str:
    return StudyPoint(row["arm"], float(row["radius"]), float(row["vmax"]), float(row["stiffness"])).key


def evaluate_in_process(points: Iterable[StudyPoint], settings: StudySettings | None = None) -> list[dict[str, Any]]:
    """The same rows by a plain loop in this process (the reference the Dask runs are compared with)."""
    settings = StudySettings() if settings is None else settings
    return [evaluate(p, settings) for p in points]


def parse_range(parameter: str, text: str) -> tuple[float, ...]:
    """``A:B:N`` → N evenly spaced values from A to B (both included); a single number → that value."""
    parts = text.split(":")
    try:
        if len(parts) == 1:
            values: tuple[float, ...] = (float(parts[0]),)
        elif len(parts) == 3:
            a, b, n = float(parts[0]), float(parts[1]), int(parts[2])
            if n < 1 or (n == 1 and a != b):
                raise ValueError
            values = tuple(a + (b - a) * i / (n - 1) for i in range(n)) if n > 1 else (a,)
        else:
            raise ValueError
    except ValueError:
        raise InvalidInput(parameter, f"{text!r}", "A:B:N (N ≥ 2 values from A to B) or one number") from None
    if not all(math.isfinite(v) and v > 0 for v in values):
        raise InvalidInput(parameter, f"{text!r} gives {values}", "positive finite values")
    return values
