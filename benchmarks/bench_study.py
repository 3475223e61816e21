"""Benchmarks of the tracking study (``loopkin study tracking``), all measured in one run on this machine:

- per-evaluation cost of one simulation of the paper's trajectory (R = 9 mm, v_max = 0.25 m/s, default drives), per
  arm, with its RK4 step and the cost per step;
- the sweep's throughput over the same ≥ 200 cheap points, in **interleaved blocks**: the points are cut into blocks
  of ``--block`` (default 20) and every block is run, one configuration after the other (the order reversed every
  other block), as

  - ``plain``: a plain loop in this process (which only hands out the blocks: every other configuration runs in
    processes of its own);
  - ``plain_process`` and ``plain_process_b``: the same loop in each of two separate plain processes (no Dask in
    them: the baseline a worker process is compared with; the two differ by up to ~10 % on this machine, as any two
    processes do, from where their memory happens to lie, so both are timed and their ratio reported);
  - ``dask1``: ``run_sweep`` on the LocalCluster the sweep itself starts (``loopkin.study.sweep.local_cluster``) of
    1 single-threaded worker, writing its table into a fresh folder, as a real sweep of one block would; the
    cluster's scheduler and client in a process of their own, as in ``loopkin study tracking`` (in one process
    with other clusters' schedulers, the client answered late enough to leave the worker idle: +16-25 % against
    +4 % alone);
  - ``dask1_per_point``: the same with one point per batch (``batch_seconds=0``), to show what batching saves;
  - ``dask1_stock`` (with ``--stock``): the same on a 1-worker LocalCluster with Dask's stock worker settings;
  - ``dask2``: ``run_sweep`` on a 2-worker LocalCluster;
  - ``two_processes``: two plain processes each looping over half the block (the machine's own 2-way limit).

  Every cluster and process is started (start-up timed apart, not counted) and warmed up before the first block and
  kept until the last, so each block's configurations run within seconds of each other: this machine's speed
  drifts by up to ±30 % over seconds to minutes (a virtual machine's neighbours), and only configurations timed
  side by side can be compared. Totals are sums over all blocks; each ratio is given as the ratio of totals and as
  the median (with the range) of the per-block ratios;
- Dask's overhead = (1-worker sweep time) / (plain loop time) − 1, against the loop in this process and against the
  mean of the two plain processes (per block); the 2-vs-1 speed-up (``dask1 / dask2``) against the 2-process limit
  (the mean of ``plain_process`` and ``plain_process_b`` over ``two_processes``: the same processes, alone and
  together);
- CPU time of each configuration's process(es) over its blocks (a cluster's: its workers', simulation thread and
  event loop);
- each worker's resident memory after the blocks;
- with ``--causes``, the two costs a Dask worker used to add, each timed inside one process, alternating per block
  of 10 evaluations (so that no process-to-process spread enters): glibc's malloc settings (Dask's nanny sets
  ``MALLOC_TRIM_THRESHOLD_=65536``, which also fixes the mmap threshold at 128 KiB) against
  ``loopkin.study.sweep.WORKER_MALLOC``, switched with ``mallopt`` in a plain process, CPU time and page faults;
  and, in one worker of the sweep's LocalCluster, evaluations in the task's own context (a copy of the worker's)
  against a new, empty ``contextvars.Context`` (what ``evaluate_points`` does), CPU time of the simulation thread.

- with ``--runs N``, the throughput measurement N times over, each run with fresh processes and clusters (every
  process keeps its own speed from start to end, a few per cent from any other's, so one run draws each
  configuration's processes once), the order of the configurations reversed every other run (so that a drift of
  the machine over a run does not favour the configurations timed first), and the runs taken together
  (``pooled``): every ratio of the totals over all runs, the spread of the per-run figures, and the verdict of
  the rule fixed before the runs it judges (``JUDGED_RUNS`` and the constants beside it). The judging run is
  ``--runs 10 --block 200``: 2 000 evaluations in ten sweeps of 200 per configuration.

    python benchmarks/bench_study.py [--quick] [--rounds N] [--block N] [--runs N] [--stock] [--causes] [--out PATH]

``--rounds N``: the points N times over (default 1: 200 evaluations per configuration). ``--quick``: 40 points
instead of 200 (a smoke run; the overhead criterion is stated for ≥ 200).
"""

from __future__ import annotations

import argparse
import json
import multiprocessing
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

from loopkin.study.evaluate import StudyPoint, evaluate
from loopkin.study.sweep import grid_points, local_cluster, run_sweep


def _load() -> str:
    return " ".join(f"{x:.2f}" for x in os.getloadavg())


def _points(quick: bool) -> list[StudyPoint]:
    # The anthropomorphic arm at 1-1.4 m/s (t_e 0.13-0.26 s, h ≤ 0.1 ms: 1300-2600 steps per run), so that 200
    # evaluations take seconds, not minutes: a harder test of Dask's per-task overhead than the default sweep's.
    radii = [0.006 + 0.014 * i / 9 for i in range(10)]
    speeds = [1.0, 1.1, 1.2, 1.3, 1.4]
    stiffness = [1.0, 2.0] if quick else [0.5, 1.0, 2.0, 4.0]
    points = grid_points(["anthropomorphic"], radii, speeds, stiffness)
    return points[:40] if quick else points


def _loop(points: list[StudyPoint]) -> int:
    return sum(1 for p in points if evaluate(p)["status"] == "ok")


def per_evaluation() -> list[dict[str, Any]]:
    rows = []
    for arm in ("anthropomorphic", "scara", "cartesian"):
        point = StudyPoint(arm, 0.009, 0.25, 1.0)
        evaluate(point)  # warm-up: arm loaded and cached, imports done
        times = []
        for _ in range(3):
            start = time.perf_counter()
            row = evaluate(point)
            times.append(time.perf_counter() - start)
        best = min(times)
        rows.append(
            {
                "arm": arm,
                "seconds": best,
                "h_s": row["h"],
                "steps": row["steps"],
                "us_per_step": 1e6 * best / row["steps"],
            }
        )
    return rows


def _rss() -> int:
    import psutil

    return int(psutil.Process().memory_info().rss)


def _serve_plain(connection: Any) -> None:
    """A plain process (no Dask), serving :class:`_Server` requests: ``run`` loops over the points."""
    _serve(connection, lambda points, options: _loop(points), _loop, lambda: [_rss()], time.process_time)


def _serve_sweep(connection: Any, workers: int, stock: bool) -> None:
    """A sweep's own process, as ``loopkin study tracking`` is one: a LocalCluster of ``workers`` (the sweep's own,
    or with ``stock`` Dask's default settings) and its client in this process; ``run`` is ``run_sweep`` on the
    points into a fresh folder. CPU seconds are the workers' (simulation thread and event loop)."""
    cluster, client = _cluster(workers, stock=stock)

    def sweep(points: list[StudyPoint], options: dict[str, Any]) -> None:
        with tempfile.TemporaryDirectory() as folder:
            run_sweep(points, Path(folder) / "sweep", progress=False, client=client, **options)

    with cluster, client:
        _serve(
            connection,
            sweep,
            lambda points: client.run(_loop, points),  # warm-up on every worker
            lambda: list(client.run(_rss).values()),
            lambda: _worker_cpu(client),
        )


def _serve(connection: Any, run: Any, warm: Any, rss: Any, cpu: Any) -> None:
    """Answer requests until sent None: ("warm", points) → None; ("run", points, options) → (wall, CPU) seconds;
    ("rss",) → resident bytes of the processes doing the work."""
    while (request := connection.recv()) is not None:
        if request[0] == "warm":
            warm(request[1])
            connection.send(None)
        elif request[0] == "run":
            before, start = cpu(), time.perf_counter()
            run(request[1], request[2])
            connection.send((time.perf_counter() - start, cpu() - before))
        else:
            connection.send(rss())


class _Server:
    """A spawned process running ``target(connection, *args)`` (:func:`_serve_plain` or :func:`_serve_sweep`). Not
    a daemon: a sweep's process starts the nannies' worker processes."""

    def __init__(self, target: Any, *args: Any) -> None:
        context = multiprocessing.get_context("spawn")
        self.connection, child = context.Pipe()
        self.process = context.Process(target=target, args=(child, *args))
        self.process.start()

    def ask(self, *request: Any) -> Any:
        self.connection.send(request)
        return self.connection.recv()

    def start(self, points: list[StudyPoint], **options: Any) -> None:
        self.connection.send(("run", points, options))

    def result(self) -> tuple[float, float]:
        wall, cpu = self.connection.recv()
        return float(wall), float(cpu)

    def close(self) -> None:
        try:
            self.connection.send(None)
            self.process.join(timeout=60)
        finally:
            if self.process.is_alive():
                self.process.kill()


def _cluster(n: int, *, stock: bool) -> tuple[Any, Any]:
    """A LocalCluster of ``n`` workers and its Client: the sweep's own, or with ``stock`` Dask's default settings."""
    import logging

    from distributed import Client, LocalCluster

    if stock:
        cluster = LocalCluster(
            n_workers=n,
            threads_per_worker=1,
            processes=True,
            host="127.0.0.1",
            scheduler_port=0,
            dashboard_address="127.0.0.1:0",
            silence_logs=logging.WARNING,
        )
    else:
        cluster = local_cluster(n)
    return cluster, Client(cluster)


def _worker_cpu(client: Any) -> float:
    return float(sum(client.run(time.process_time).values()))


def _ratio_stats(numerator: list[float], denominator: list[float]) -> dict[str, float]:
    ratios = sorted(a / b for a, b in zip(numerator, denominator, strict=True))
    return {
        "of_totals": sum(numerator) / sum(denominator),
        "median": statistics.median(ratios),
        "min": ratios[0],
        "max": ratios[-1],
    }


def throughput(
    points: list[StudyPoint], rounds: int, block: int, stock: bool = False, reverse: bool = False
) -> dict[str, Any]:
    """Every configuration on every block of ``points`` (``rounds`` times over), interleaved (module docstring);
    with ``reverse``, the first block runs them in reverse order."""
    out: dict[str, Any] = {
        "evaluations": len(points) * rounds,
        "block": block,
        "load_before": _load(),
        "reversed": reverse,
    }
    servers: dict[str, _Server] = {}
    try:
        for name, target, args in [
            ("plain_a", _serve_plain, ()),
            ("plain_b", _serve_plain, ()),
            ("dask1", _serve_sweep, (1, False)),
            ("dask2", _serve_sweep, (2, False)),
        ] + ([("dask1_stock", _serve_sweep, (1, True))] if stock else []):
            started = time.perf_counter()
            servers[name] = _Server(target, *args)
            servers[name].ask("warm", points[:2])  # imports, the arm cache, every worker
            out[f"{name}_startup_s"] = time.perf_counter() - started
        _loop(points[:2])

        def plain(chunk: list[StudyPoint]) -> tuple[float, float]:
            cpu, start = time.process_time(), time.perf_counter()
            _loop(chunk)
            return time.perf_counter() - start, time.process_time() - cpu

        def on(name: str, **options: Any) -> Any:
            def run(chunk: list[StudyPoint]) -> tuple[float, float]:
                servers[name].start(chunk, **options)
                return servers[name].result()

            return run

        def two_processes(chunk: list[StudyPoint]) -> tuple[float, float]:
            half = len(chunk) // 2
            start = time.perf_counter()
            servers["plain_a"].start(chunk[:half])
            servers["plain_b"].start(chunk[half:])
            cpu = servers["plain_a"].result()[1] + servers["plain_b"].result()[1]
            return time.perf_counter() - start, cpu

        subjects = {
            "plain": plain,
            "plain_process": on("plain_a"),
            "plain_process_b": on("plain_b"),
            "dask1": on("dask1"),
            "dask1_per_point": on("dask1", batch_seconds=0),
            "dask2": on("dask2"),
            **({"dask1_stock": on("dask1_stock")} if stock else {}),
            "two_processes": two_processes,
        }
        times: dict[str, list[float]] = {name: [] for name in subjects}
        cpu: dict[str, float] = dict.fromkeys(subjects, 0.0)
        blocks = [points[i : i + block] for _ in range(rounds) for i in range(0, len(points), block)]
        for b, chunk in enumerate(blocks):
            for name in list(subjects) if (b + reverse) % 2 == 0 else list(subjects)[::-1]:
                wall, used = subjects[name](chunk)
                times[name].append(wall)
                cpu[name] += used
        out["load_after"] = _load()
        for name in subjects:
            out[f"{name}_cpu_s"] = cpu[name]
        for name, server in servers.items():
            out[f"{name}_rss_mb"] = [v / 2**20 for v in server.ask("rss")]
    finally:
        for server in servers.values():
            server.close()
    for name, values in times.items():
        out[f"{name}_s"] = sum(values)
        out[f"{name}_blocks_s"] = values
    out["plain_process_vs_plain"] = _ratio_stats(times["plain_process"], times["plain"])
    out["dask1_vs_plain"] = _ratio_stats(times["dask1"], times["plain"])
    out["dask_overhead"] = out["dask1_vs_plain"]["of_totals"] - 1.0
    # A worker is a process of its own: the plain processes are its baseline. Any two processes here run the same
    # loop a few per cent apart (where their memory lies), hence two, and the ratio of the pair.
    out["dask1_vs_plain_process"] = _ratio_stats(times["dask1"], times["plain_process"])
    out["dask_overhead_vs_plain_process"] = out["dask1_vs_plain_process"]["of_totals"] - 1.0
    out["plain_process_b_vs_plain_process"] = _ratio_stats(times["plain_process_b"], times["plain_process"])
    both = [(a + b) / 2 for a, b in zip(times["plain_process"], times["plain_process_b"], strict=True)]
    out["dask1_vs_plain_processes"] = _ratio_stats(times["dask1"], both)
    out["dask_overhead_vs_plain_processes"] = out["dask1_vs_plain_processes"]["of_totals"] - 1.0
    out["dask1_per_point_vs_plain_processes"] = _ratio_stats(times["dask1_per_point"], both)
    out["dask1_per_point_vs_dask1"] = _ratio_stats(times["dask1_per_point"], times["dask1"])
    if stock:
        out["dask1_stock_vs_plain"] = _ratio_stats(times["dask1_stock"], times["plain"])
        out["dask_overhead_stock_workers"] = out["dask1_stock_vs_plain"]["of_totals"] - 1.0
    out["dask1_cpu_vs_plain_processes"] = 2 * cpu["dask1"] / (cpu["plain_process"] + cpu["plain_process_b"])
    out["dask_speedup_2_over_1"] = out["dask1_s"] / out["dask2_s"]
    # Two plain processes against one (the mean of the two alone): what 2 cores give these processes here.
    out["machine_limit_2_processes"] = (out["plain_process_s"] + out["plain_process_b_s"]) / 2 / out["two_processes_s"]
    out["speedup_vs_limit"] = out["dask_speedup_2_over_1"] / out["machine_limit_2_processes"]
    return out


#: The rule by which ``--runs`` judges issue 13's two targets, fixed before the runs it judges (module docstring):
#: at least JUDGED_RUNS runs of at least JUDGED_EVALUATIONS evaluations each, every run with fresh processes and
#: clusters; Dask's overhead (1-worker sweep against the loop in the benchmark's process) by the totals over all
#: runs ≤ OVERHEAD_TARGET, and the 2-worker speed-up over 1, by the totals, within SPEEDUP_TOLERANCE of the
#: 2-process limit by the totals.
JUDGED_RUNS = 10
JUDGED_EVALUATIONS = 200
OVERHEAD_TARGET = 0.10
SPEEDUP_TOLERANCE = 0.10


def _spread(values: list[float]) -> dict[str, float]:
    mean = statistics.fmean(values)
    sd = statistics.stdev(values) if len(values) > 1 else float("nan")
    over = sum(v > OVERHEAD_TARGET for v in values)
    return {
        "mean": mean,
        "sd": sd,
        "se": sd / len(values) ** 0.5,
        "median": statistics.median(values),
        "min": min(values),
        "max": max(values),
        "over_target": over,
    }


def pooled(runs: list[dict[str, Any]]) -> dict[str, Any]:
    """``throughput`` results of separate runs taken together: each ratio of the totals over every run, the spread
    of the per-run figures, and the verdict of the rule above (``None``: too few runs or evaluations to judge)."""

    def total(key: str) -> float:
        return sum(run[key] for run in runs)

    both = total("plain_process_s") / 2 + total("plain_process_b_s") / 2
    speedup = total("dask1_s") / total("dask2_s")
    limit = both / total("two_processes_s")
    out: dict[str, Any] = {
        "runs": len(runs),
        "evaluations": sum(run["evaluations"] for run in runs),
        "dask_overhead": total("dask1_s") / total("plain_s") - 1.0,
        "dask_overhead_vs_plain_processes": total("dask1_s") / both - 1.0,
        "dask1_cpu_vs_plain_processes": 2
        * total("dask1_cpu_s")
        / (total("plain_process_cpu_s") + total("plain_process_b_cpu_s")),
        "plain_processes_vs_plain": both / total("plain_s"),
        "dask_speedup_2_over_1": speedup,
        "machine_limit_2_processes": limit,
        "speedup_vs_limit": speedup / limit,
        "per_run_dask_overhead": _spread([run["dask_overhead"] for run in runs]),
        "per_run_dask_overhead_vs_plain_processes": _spread([run["dask_overhead_vs_plain_processes"] for run in runs]),
    }
    judged = len(runs) >= JUDGED_RUNS and min(run["evaluations"] for run in runs) >= JUDGED_EVALUATIONS
    out["overhead_target_met"] = out["dask_overhead"] <= OVERHEAD_TARGET if judged else None
    out["speedup_target_met"] = abs(out["speedup_vs_limit"] - 1.0) <= SPEEDUP_TOLERANCE if judged else None
    return out


def _alternated(points: list[StudyPoint], block: int, modes: dict[str, Any]) -> dict[str, list[float]]:
    """``points`` in blocks, each block once per mode (the order reversed every other block): ``modes[name](chunk)``
    runs one. The thread's CPU seconds per mode and block."""
    cpu: dict[str, list[float]] = {name: [] for name in modes}
    for b, start in enumerate(range(0, len(points), block)):
        for name in list(modes) if b % 2 == 0 else list(modes)[::-1]:
            before = time.thread_time()
            modes[name](points[start : start + block])
            cpu[name].append(time.thread_time() - before)
    return cpu


def _malloc_ab(points: list[StudyPoint], block: int) -> dict[str, Any]:
    """In this (plain) process: each block once with Dask's malloc settings and once with WORKER_MALLOC
    (``mallopt``). CPU seconds and page faults per mode."""
    import ctypes
    import resource

    from loopkin.study.sweep import WORKER_MALLOC

    libc = ctypes.CDLL("libc.so.6")
    m_trim_threshold, m_mmap_threshold = -1, -3  # glibc's mallopt parameters
    faults = {"dask": 0, "worker_malloc": 0}

    def run(mode: str, trim: int, mmap: int) -> Any:
        def loop(chunk: list[StudyPoint]) -> None:
            if libc.mallopt(m_trim_threshold, trim) != 1 or libc.mallopt(m_mmap_threshold, mmap) != 1:
                raise RuntimeError("mallopt refused the settings")
            libc.malloc_trim(0)
            before = resource.getrusage(resource.RUSAGE_SELF).ru_minflt
            _loop(chunk)
            faults[mode] += resource.getrusage(resource.RUSAGE_SELF).ru_minflt - before

        return loop

    _loop(points[:2])
    cpu = _alternated(
        points,
        block,
        {
            "dask": run("dask", 65536, 128 << 10),
            "worker_malloc": run(
                "worker_malloc", WORKER_MALLOC["MALLOC_TRIM_THRESHOLD_"], WORKER_MALLOC["MALLOC_MMAP_THRESHOLD_"]
            ),
        },
    )
    return {
        "cpu_s": {m: sum(v) for m, v in cpu.items()},
        "faults_per_evaluation": {m: f / len(points) for m, f in faults.items()},
        "dask_vs_worker_malloc": _ratio_stats(cpu["dask"], cpu["worker_malloc"]),
    }


def _context_ab(points: list[StudyPoint], block: int) -> dict[str, Any]:
    """In a task on a worker: each block once in the task's context and once in a new, empty one. CPU seconds of
    the simulation thread per mode."""
    import contextvars

    variables = len(contextvars.copy_context())
    modes = {"task_context": _loop, "empty_context": lambda chunk: contextvars.Context().run(_loop, chunk)}
    cpu = _alternated(points, block, modes)
    return {
        "variables_in_task_context": variables,
        "cpu_s": {m: sum(v) for m, v in cpu.items()},
        "task_vs_empty_context": _ratio_stats(cpu["task_context"], cpu["empty_context"]),
    }


def _serve_causes(connection: Any) -> None:
    """``connection`` gets the points and block, and sends back both measurements of ``--causes``."""
    from distributed import Client

    points, block = connection.recv()
    result: dict[str, Any] = {"malloc": _malloc_ab(points, block)}
    with local_cluster(2) as cluster, Client(cluster) as client:  # two workers: two samples of the context's cost
        client.run(_loop, points[:2])
        futures = [
            client.submit(_context_ab, points, block, workers=[address], pure=False)
            for address in client.scheduler_info()["workers"]
        ]
        result["context"] = client.gather(futures)
    connection.send(result)


def causes(points: list[StudyPoint], block: int = 10) -> dict[str, Any]:
    """The ``--causes`` measurements (module docstring), in a spawned process of their own."""
    server = _Server(_serve_causes)
    try:
        server.connection.send((points, block))
        result: dict[str, Any] = server.connection.recv()
    finally:
        server.process.join(timeout=60)
        if server.process.is_alive():
            server.process.kill()
    return result


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--quick", action="store_true")
    parser.add_argument("--out", type=Path, default=Path("bench-study.json"))
    parser.add_argument("--rounds", type=int, default=1, help="times over the points (default 1)")
    parser.add_argument("--block", type=int, default=20, help="points per interleaved block (default 20)")
    parser.add_argument("--stock", action="store_true", help="add a 1-worker sweep with Dask's stock settings")
    parser.add_argument("--causes", action="store_true", help="time the malloc and context costs (docstring)")
    parser.add_argument("--runs", type=int, default=1, help="separate runs, fresh processes each (default 1)")
    args = parser.parse_args()
    for name in ("rounds", "block", "runs"):
        if getattr(args, name) < 1:
            parser.error(f"--{name} must be a positive integer, got {getattr(args, name)}")
    results: dict[str, Any] = {
        "cpus": len(os.sched_getaffinity(0)),
        "python": sys.version.split()[0],
        "per_evaluation": per_evaluation(),
    }
    runs = []
    for run in range(args.runs):
        runs.append(throughput(_points(args.quick), args.rounds, args.block, stock=args.stock, reverse=run % 2 == 1))
        if args.runs > 1:
            print(f"run {run + 1}/{args.runs}: Dask's overhead {runs[-1]['dask_overhead']:+.1%}", file=sys.stderr)
    results["throughput"] = runs[0] if args.runs == 1 else runs
    if args.runs > 1:
        results["pooled"] = pooled(runs)
    if args.causes:
        results["causes"] = causes(_points(args.quick))
    print(json.dumps(results, indent=2))
    args.out.write_text(json.dumps(results, indent=2) + "\n")


if __name__ == "__main__":
    main()
