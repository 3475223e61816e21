"""Benchmarks of the tracking study (``loopkin study tracking``), all measured in one run on this machine:

- per-evaluation cost of one simulation of the paper's trajectory (R = 9 mm, v_max = 0.25 m/s, default drives), per
  arm, with its RK4 step and the cost per step;
- the sweep's throughput over the same ≥ 200 cheap points: a plain in-process loop, then ``run_sweep`` on the
  LocalCluster the sweep itself starts (``loopkin.study.sweep.local_cluster``) of 1 and of 2 single-threaded worker
  processes (cluster start-up timed apart, not counted), and two plain processes each looping over half the points
  (the machine's own 2-way limit);
- Dask's overhead = (1-worker sweep time) / (plain loop time) − 1, the 2-vs-1 speed-up against the 2-process limit;
- for comparison, the same 1-worker sweep on a LocalCluster with Dask's stock worker settings (``dask1_stock_s``,
  without ``sweep.WORKER_CONFIG``; ``--no-stock`` leaves it out);
- CPU time, which the neighbours' load disturbs less than wall time: of the plain loop's process, and of the
  worker processes of each sweep (the simulation thread and the event loop; not the scheduler and client, which run
  in this process);
- resident memory of each worker after the sweep.

    python benchmarks/bench_study.py [--quick] [--rounds N] [--out PATH]

``--quick``: 40 points instead of 200 (a smoke run; the overhead criterion is stated for ≥ 200).
"""

from __future__ import annotations

import argparse
import json
import multiprocessing
import os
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
        rows.append({"arm": arm, "seconds": best, "h_s": row["h"], "steps": row["steps"],
                     "us_per_step": 1e6 * best / row["steps"]})  # fmt: skip
    return rows


def _rss() -> int:
    import psutil

    return int(psutil.Process().memory_info().rss)


def _dask(points: list[StudyPoint], n: int, out: dict[str, Any], *, stock: bool = False) -> float:
    """``run_sweep`` over ``points`` on a new LocalCluster of ``n`` workers: the sweep's own (``local_cluster``),
    or with ``stock`` one with Dask's default worker settings; start-up and warm-up not counted."""
    import logging

    from distributed import Client, LocalCluster

    name = f"dask{n}" + ("_stock" if stock else "")
    start = time.perf_counter()
    if stock:
        cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True, host="127.0.0.1", scheduler_port=0,
                               dashboard_address="127.0.0.1:0", silence_logs=logging.WARNING)  # fmt: skip
    else:
        cluster = local_cluster(n)
    client = Client(cluster)
    out.setdefault(f"{name}_startup_s", []).append(time.perf_counter() - start)
    client.run(evaluate, points[0])  # warm-up on every worker, as for the pool
    cpu = client.run(time.process_time)
    with tempfile.TemporaryDirectory() as folder:
        result = run_sweep(points, Path(folder) / "sweep", progress=False, client=client)
    cpu = {worker: seconds - cpu[worker] for worker, seconds in client.run(time.process_time).items()}
    out.setdefault(f"{name}_worker_cpu_s", []).append(sum(cpu.values()))
    out[f"{name}_worker_rss_mb"] = [v / 2**20 for v in client.run(_rss).values()]
    client.close()
    cluster.close()
    return result.seconds


def _plain(points: list[StudyPoint], out: dict[str, Any]) -> float:
    start, cpu = time.perf_counter(), time.process_time()
    _loop(points)
    out.setdefault("plain_loop_cpu_s", []).append(time.process_time() - cpu)
    return time.perf_counter() - start


def _two_processes(points: list[StudyPoint]) -> float:
    half = len(points) // 2
    with multiprocessing.get_context("spawn").Pool(2) as pool:
        pool.map(_loop, [points[:2], points[2:4]])  # warm-up: imports, arm cache
        start = time.perf_counter()
        pool.map(_loop, [points[:half], points[half:]])
        return time.perf_counter() - start


def throughput(points: list[StudyPoint], rounds: int, stock: bool = True) -> dict[str, Any]:
    """Each configuration ``rounds`` times, the order reversed every other round (so slow drift of the machine's
    load hits all alike); the best time of each is kept (and every time in ``*_all``)."""
    out: dict[str, Any] = {"evaluations": len(points), "load_before": _load()}
    subjects = {
        "plain_loop_s": lambda: _plain(points, out),
        "two_processes_s": lambda: _two_processes(points),
        "dask1_s": lambda: _dask(points, 1, out),
        "dask2_s": lambda: _dask(points, 2, out),
    }
    if stock:
        subjects["dask1_stock_s"] = lambda: _dask(points, 1, out, stock=True)
    times: dict[str, list[float]] = {name: [] for name in subjects}
    for r in range(rounds):
        for name in list(subjects) if r % 2 == 0 else list(subjects)[::-1]:
            times[name].append(subjects[name]())
    for name, values in times.items():
        out[name] = min(values)
        out[name.removesuffix("_s") + "_all_s"] = values
    out["load_after"] = _load()
    out["dask_overhead"] = out["dask1_s"] / out["plain_loop_s"] - 1.0
    if stock:
        out["dask_overhead_stock_workers"] = out["dask1_stock_s"] / out["plain_loop_s"] - 1.0
    plain_cpu = min(out["plain_loop_cpu_s"])
    for name in ("dask1", "dask1_stock") if stock else ("dask1",):
        out[f"{name}_cpu_overhead"] = min(out[f"{name}_worker_cpu_s"]) / plain_cpu - 1.0
    out["dask_speedup_2_over_1"] = out["dask1_s"] / out["dask2_s"]
    out["machine_limit_2_processes"] = out["plain_loop_s"] / out["two_processes_s"]
    out["speedup_vs_limit"] = out["dask_speedup_2_over_1"] / out["machine_limit_2_processes"]
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--quick", action="store_true")
    parser.add_argument("--out", type=Path, default=Path("bench-study.json"))
    parser.add_argument("--rounds", type=int, default=2, help="repeats of each configuration (default 2)")
    parser.add_argument("--no-stock", action="store_true", help="leave out the stock-settings 1-worker sweep")
    args = parser.parse_args()
    results = {
        "cpus": len(os.sched_getaffinity(0)),
        "python": sys.version.split()[0],
        "per_evaluation": per_evaluation(),
        "throughput": throughput(_points(args.quick), args.rounds, stock=not args.no_stock),
    }
    print(json.dumps(results, indent=2))
    args.out.write_text(json.dumps(results, indent=2) + "\n")


if __name__ == "__main__":
    main()
