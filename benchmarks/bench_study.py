"""Benchmarks of the tracking study (``loopkin study tracking``), all measured in one run on this machine:

- per-evaluation cost of one simulation of the paper's trajectory (R = 9 mm, v_max = 0.25 m/s, default drives), per
  arm, with its RK4 step and the cost per step;
- the sweep's throughput over the same ≥ 200 cheap points, in **interleaved blocks**: the points are cut into blocks
  of ``--block`` (default 20) and every block is run, one configuration after the other (the order reversed every
  other block), as

  - ``plain``: a plain loop in this process;
  - ``plain_process``: a plain loop in a separate plain process (no Dask in it: a second baseline, whose ratio to
    ``plain`` shows how finely this machine can measure at all);
  - ``dask1``: ``run_sweep`` on the LocalCluster the sweep itself starts (``loopkin.study.sweep.local_cluster``) of
    1 single-threaded worker, writing its table into a fresh folder, as a real sweep of one block would;
  - ``dask1_stock``: the same on a 1-worker LocalCluster with Dask's stock worker settings (``--no-stock`` leaves
    it out);
  - ``dask2``: ``run_sweep`` on a 2-worker LocalCluster;
  - ``two_processes``: two plain processes each looping over half the block (the machine's own 2-way limit).

  Every cluster and process is started (start-up timed apart, not counted) and warmed up before the first block and
  kept until the last, so each block's configurations run within seconds of each other: this machine's speed
  drifts by up to ±30 % over seconds to minutes (a virtual machine's neighbours), and only configurations timed
  side by side can be compared. Totals are sums over all blocks; each ratio is given as the ratio of totals and as
  the median (with the range) of the per-block ratios;
- Dask's overhead = (1-worker sweep time) / (plain loop time) − 1, the 2-vs-1 speed-up (``dask1 / dask2``) against
  the 2-process limit (``plain / two_processes``);
- CPU time of the plain loop and of each cluster's worker processes (simulation thread and event loop);
- each worker's resident memory after the blocks.

    python benchmarks/bench_study.py [--quick] [--rounds N] [--block N] [--no-stock] [--out PATH]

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
        rows.append({"arm": arm, "seconds": best, "h_s": row["h"], "steps": row["steps"],
                     "us_per_step": 1e6 * best / row["steps"]})  # fmt: skip
    return rows


def _rss() -> int:
    import psutil

    return int(psutil.Process().memory_info().rss)


def _serve(connection: Any) -> None:
    """A plain process (no Dask): loop over the points it is sent, answer with the wall time, until sent None."""
    while (points := connection.recv()) is not None:
        start = time.perf_counter()
        _loop(points)
        connection.send(time.perf_counter() - start)


class _PlainProcess:
    """A spawned plain process running :func:`_serve`."""

    def __init__(self) -> None:
        context = multiprocessing.get_context("spawn")
        self.connection, child = context.Pipe()
        self.process = context.Process(target=_serve, args=(child,), daemon=True)
        self.process.start()

    def send(self, points: list[StudyPoint]) -> None:
        self.connection.send(points)

    def receive(self) -> float:
        seconds: float = self.connection.recv()
        return seconds

    def cpu_seconds(self) -> float:
        import psutil

        times = psutil.Process(self.process.pid).cpu_times()
        return float(times.user + times.system)

    def close(self) -> None:
        self.connection.send(None)
        self.process.join(timeout=10)


def _cluster(n: int, *, stock: bool) -> tuple[Any, Any]:
    """A LocalCluster of ``n`` workers and its Client: the sweep's own, or with ``stock`` Dask's default settings."""
    import logging

    from distributed import Client, LocalCluster

    if stock:
        cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True, host="127.0.0.1", scheduler_port=0,
                               dashboard_address="127.0.0.1:0", silence_logs=logging.WARNING)  # fmt: skip
    else:
        cluster = local_cluster(n)
    return cluster, Client(cluster)


def _worker_cpu(client: Any) -> float:
    return float(sum(client.run(time.process_time).values()))


def _ratio_stats(numerator: list[float], denominator: list[float]) -> dict[str, float]:
    ratios = sorted(a / b for a, b in zip(numerator, denominator, strict=True))
    return {"of_totals": sum(numerator) / sum(denominator), "median": statistics.median(ratios),
            "min": ratios[0], "max": ratios[-1]}  # fmt: skip


def throughput(points: list[StudyPoint], rounds: int, block: int, stock: bool = True) -> dict[str, Any]:
    """Every configuration on every block of ``points`` (``rounds`` times over), interleaved (module docstring)."""
    out: dict[str, Any] = {"evaluations": len(points) * rounds, "block": block, "load_before": _load()}
    started = time.perf_counter()
    plain_a, plain_b = _PlainProcess(), _PlainProcess()
    for proc in (plain_a, plain_b):
        proc.send(points[:2])  # warm-up: imports, arm cache
    for proc in (plain_a, plain_b):
        proc.receive()
    out["plain_processes_startup_s"] = time.perf_counter() - started
    clusters: dict[str, tuple[Any, Any]] = {}
    for name, n, is_stock in [("dask1", 1, False), ("dask2", 2, False)] + ([("dask1_stock", 1, True)] if stock else []):
        started = time.perf_counter()
        clusters[name] = _cluster(n, stock=is_stock)
        out[f"{name}_startup_s"] = time.perf_counter() - started
        clusters[name][1].run(evaluate, points[0])  # warm-up on every worker, as for the plain processes
    _loop(points[:2])

    def plain(chunk: list[StudyPoint]) -> float:
        start = time.perf_counter()
        _loop(chunk)
        return time.perf_counter() - start

    def plain_process(chunk: list[StudyPoint]) -> float:
        plain_a.send(chunk)
        return plain_a.receive()

    def two_processes(chunk: list[StudyPoint]) -> float:
        half = len(chunk) // 2
        start = time.perf_counter()
        plain_a.send(chunk[:half])
        plain_b.send(chunk[half:])
        plain_a.receive()
        plain_b.receive()
        return time.perf_counter() - start

    def sweep(name: str) -> Any:
        def run(chunk: list[StudyPoint]) -> float:
            with tempfile.TemporaryDirectory() as folder:
                return run_sweep(chunk, Path(folder) / "sweep", progress=False, client=clusters[name][1]).seconds

        return run

    subjects = {"plain": plain, "plain_process": plain_process, **{name: sweep(name) for name in clusters},
                "two_processes": two_processes}  # fmt: skip
    times: dict[str, list[float]] = {name: [] for name in subjects}
    cpu_before = {name: _worker_cpu(client) for name, (_, client) in clusters.items()}
    plain_cpu = 0.0
    process_cpu = plain_a.cpu_seconds()
    blocks = [points[i : i + block] for _ in range(rounds) for i in range(0, len(points), block)]
    for b, chunk in enumerate(blocks):
        for name in list(subjects) if b % 2 == 0 else list(subjects)[::-1]:
            cpu = time.process_time()
            times[name].append(subjects[name](chunk))
            if name == "plain":
                plain_cpu += time.process_time() - cpu
    out["load_after"] = _load()
    out["plain_cpu_s"] = plain_cpu
    for name, (cluster, client) in clusters.items():
        out[f"{name}_worker_cpu_s"] = _worker_cpu(client) - cpu_before[name]
        out[f"{name}_worker_rss_mb"] = [v / 2**20 for v in client.run(_rss).values()]
        client.close()
        cluster.close()
    out["plain_process_cpu_s_incl_two_processes"] = plain_a.cpu_seconds() - process_cpu
    plain_a.close()
    plain_b.close()
    for name, values in times.items():
        out[f"{name}_s"] = sum(values)
        out[f"{name}_blocks_s"] = values
    out["plain_process_vs_plain"] = _ratio_stats(times["plain_process"], times["plain"])
    out["dask1_vs_plain"] = _ratio_stats(times["dask1"], times["plain"])
    out["dask_overhead"] = out["dask1_vs_plain"]["of_totals"] - 1.0
    # The parent also hosts the clusters' schedulers (idle between their blocks, but their event loops share this
    # process's GIL with the plain loop): the plain process is the stricter baseline.
    out["dask1_vs_plain_process"] = _ratio_stats(times["dask1"], times["plain_process"])
    out["dask_overhead_vs_plain_process"] = out["dask1_vs_plain_process"]["of_totals"] - 1.0
    if stock:
        out["dask1_stock_vs_plain"] = _ratio_stats(times["dask1_stock"], times["plain"])
        out["dask_overhead_stock_workers"] = out["dask1_stock_vs_plain"]["of_totals"] - 1.0
    out["dask1_cpu_overhead"] = out["dask1_worker_cpu_s"] / plain_cpu - 1.0
    out["dask_speedup_2_over_1"] = out["dask1_s"] / out["dask2_s"]
    out["machine_limit_2_processes"] = out["plain_s"] / out["two_processes_s"]
    out["speedup_vs_limit"] = out["dask_speedup_2_over_1"] / out["machine_limit_2_processes"]
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--quick", action="store_true")
    parser.add_argument("--out", type=Path, default=Path("bench-study.json"))
    parser.add_argument("--rounds", type=int, default=1, help="times over the points (default 1)")
    parser.add_argument("--block", type=int, default=20, help="points per interleaved block (default 20)")
    parser.add_argument("--no-stock", action="store_true", help="leave out the stock-settings 1-worker sweep")
    args = parser.parse_args()
    results = {
        "cpus": len(os.sched_getaffinity(0)),
        "python": sys.version.split()[0],
        "per_evaluation": per_evaluation(),
        "throughput": throughput(_points(args.quick), args.rounds, args.block, stock=not args.no_stock),
    }
    print(json.dumps(results, indent=2))
    args.out.write_text(json.dumps(results, indent=2) + "\n")


if __name__ == "__main__":
    main()
