"""Run loopkin's benchmarks, print a table and write the rows as JSON.

    python benchmarks/run.py [--quick] [--out PATH] [--only chain,ik,ik_peers,rnea,scaling,export,arms,paths]

Benchmarks (each subject and its baseline are timed in the same run, interleaved, best of the repeats):

- ``chain``: the whole chain per sample against the bare Pinocchio calls it needs (the floor), per arm;
- ``ik``: warm-started numerical IK along the paper's path against Robotics Toolbox and IKPy, per arm;
- ``ik_peers``: UR5 cold IK against TRAC-IK (3000 random poses, zero seed, 5 ms) and the UR closed form (all 8
  branches) against IK-Geo and EAIK, every answer checked by Pinocchio's FK;
- ``rnea``: loopkin's torque stage against a per-sample ``pin.rnea`` loop and ``pin.rneaInParallel``;
- ``scaling``: the whole chain for N = 1e3 … 1e6 samples, time and peak memory;
- ``export``: writing a rosbag2 and a controller-rate CSV against the solve they export;
- ``arms``: the UR5 chain with orientation vs the Pinocchio floor, UR5 numerical IK (warm vs RTB ``ik_LM``, cold on
  10 000 random poses), the batched UR closed form, the Panda's 6-D IK;
- ``paths``: the path sampler against main's 3-point sampler it replaced, and on a 5-corner clothoid polyline.

The peers come from the ``bench`` extra (``pip install -e '.[bench]'``, which ``make bench`` runs); without them
their rows say "not installed" and the rest still runs.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from pathlib import Path

# The sibling modules: Python puts this script's folder first on sys.path.
import bench_arms
import bench_chain
import bench_export
import bench_ik
import bench_ik_peers
import bench_load
import bench_paths
import bench_rnea
import bench_scaling
from common import Row, machine

BENCHMARKS = {
    "chain": bench_chain.run,
    "ik": bench_ik.run,
    "ik_peers": bench_ik_peers.run,
    "rnea": bench_rnea.run,
    "scaling": bench_scaling.run,
    "export": bench_export.run,
    "load": bench_load.run,
    "arms": bench_arms.run,
    "paths": bench_paths.run,
}


def _fmt(value: float | None, digits: int) -> str:
    if value is None:
        return ""
    if math.isnan(value):
        return "n/a"
    return f"{value:.{digits}f}"


def _details(row: Row) -> str:
    e = row.extra
    if "success_rate" in e:
        return f"success {100 * e['success_rate']:.1f} %, max err {e['max_error_m']:.1e} m"
    if "maxrss_mb" in e:
        traced = e.get("tracemalloc_peak_mb")
        traced_text = f"tracemalloc peak {traced:.1f} MB, " if traced is not None else ""
        return f"{traced_text}maxrss {e['maxrss_mb']:.0f} MB (+{e['maxrss_growth_mb']:.0f} MB)"
    return str(e.get("note", ""))


def table(rows: list[Row]) -> str:
    """The rows as a Markdown table."""
    lines = [
        "| benchmark | subject | baseline | µs/sample | ratio | details |",
        "| --- | --- | --- | ---: | ---: | --- |",
    ]
    for r in rows:
        lines.append(
            f"| {r.benchmark} | {r.subject} | {r.baseline or ''} | {_fmt(r.per_sample_us, 3)} | "
            f"{_fmt(r.ratio, 3)} | {_details(r)} |"
        )
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--quick", action="store_true", help="fewer repeats: everything in under a minute")
    parser.add_argument("--out", type=Path, default=Path("bench-results.json"), help="JSON output file")
    choices = ", ".join(BENCHMARKS)
    parser.add_argument("--only", default=",".join(BENCHMARKS), help=f"comma-separated subset of: {choices}")
    args = parser.parse_args(argv)
    names = [name.strip() for name in args.only.split(",") if name.strip()]
    unknown = sorted(set(names) - set(BENCHMARKS))
    if unknown:
        parser.error(f"unknown benchmark(s) {', '.join(unknown)}; choose from {choices}")

    start = time.perf_counter()
    rows: list[Row] = []
    for name in names:
        began = time.perf_counter()
        rows.extend(BENCHMARKS[name](args.quick))
        print(f"{name}: done in {time.perf_counter() - began:.1f} s", file=sys.stderr)
    elapsed = time.perf_counter() - start
    info = machine()
    print(f"Machine: {info['cpu']}, {info['cores']} cores ({info['cores_usable']} usable), {info['os']}")
    print(f"Python {info['python']}; " + ", ".join(f"{k} {v}" for k, v in info["versions"].items() if v))
    print(f"Timing: {info['timer']}; {'quick' if args.quick else 'full'} run, {elapsed:.0f} s\n")
    print(table(rows))
    report = {"machine": info, "quick": args.quick, "seconds": elapsed, "rows": [r.as_json() for r in rows]}
    args.out.write_text(json.dumps(report, indent=2, allow_nan=False) + "\n", encoding="utf-8")
    print(f"\nwrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
