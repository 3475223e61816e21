"""Benchmark 4: the whole chain (anthropomorphic arm) for N = 1e3, 1e4, 1e5 and 1e6 samples of the paper's plan.

Each N runs in a fresh Python subprocess (``python bench_scaling.py --child N REPEATS``), so that one size's
memory does not leak into the next. In it:

- time: best of REPEATS chain runs after one warm-up, as everywhere (``--quick`` at 1e6: one run, no warm-up);
- peak memory, two ways: ``tracemalloc``'s peak over one further chain run (every numpy buffer and Python object
  the chain allocates, measured from zero when the run starts; skipped by ``--quick`` at 1e6), and the process's
  peak resident memory (``VmHWM``, interpreter and libraries included; "maxrss" in the table) with its growth
  over the resident size before the first run.

The ratio column is µs/sample at N over µs/sample at N = 1e3: cost linear in N gives 1.
"""

from __future__ import annotations

import json
import resource
import subprocess
import sys
import time
import tracemalloc
from pathlib import Path
from typing import Any

import numpy as np

from common import Row, paper_plan
from loopkin.pipeline import solve_arm
from loopkin.robots import load_arm

ARM = "anthropomorphic"
#: N → (quick, full) repeats.
SIZES = {1_000: (5, 41), 10_000: (5, 21), 100_000: (3, 7), 1_000_000: (1, 3)}
#: From this N on, ``--quick`` skips the warm-up and the tracemalloc run (tracing makes a 1e6 run ~3× slower);
#: the memory figure is then the peak resident memory alone.
QUICK_LIGHT_FROM = 1_000_000


def _memory_mb(field: str) -> float:
    """``VmRSS`` (current) or ``VmHWM`` (peak) resident memory of this process [MB], from /proc/self/status.

    Not ``getrusage``'s ru_maxrss: Linux keeps it across fork and exec, so a child started from a big parent
    would report the parent's peak. Off Linux, ru_maxrss it is.
    """
    try:
        with open("/proc/self/status", encoding="utf-8") as status:
            for line in status:
                if line.startswith(field + ":"):
                    return int(line.split()[1]) / 1024  # kB
    except OSError:
        pass
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


def child(n: int, repeats: int, light: bool = False) -> dict[str, Any]:
    """Time and measure the chain at ``n`` samples in this process; ``light``: no warm-up, no tracemalloc run."""
    plan = paper_plan()
    arm = load_arm(ARM)
    t = np.linspace(0.0, plan.timing.t_e, n)

    def chain() -> None:
        solve_arm(plan, plan.sample(t), arm, validate=False)

    rss_before = _memory_mb("VmRSS")
    if not light:
        chain()  # warm-up
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        chain()
        times.append(time.perf_counter() - start)
    maxrss = _memory_mb("VmHWM")
    traced_peak = None
    if not light:
        tracemalloc.start()
        chain()
        traced_peak = tracemalloc.get_traced_memory()[1] / 2**20
        tracemalloc.stop()
    return {
        "n": n,
        "best_us": min(times) / n * 1e6,
        "median_us": float(np.median(times)) / n * 1e6,
        "tracemalloc_peak_mb": traced_peak,
        "maxrss_mb": maxrss,
        "maxrss_growth_mb": maxrss - rss_before,
    }


def run(quick: bool) -> list[Row]:
    rows: list[Row] = []
    base: float | None = None
    for n, (quick_repeats, full_repeats) in SIZES.items():
        repeats = quick_repeats if quick else full_repeats
        light = quick and n >= QUICK_LIGHT_FROM
        out = subprocess.run(
            [sys.executable, str(Path(__file__).resolve()), "--child", str(n), str(repeats), *(["--light"] * light)],
            check=True,
            capture_output=True,
            text=True,
        )
        result = json.loads(out.stdout.strip().splitlines()[-1])
        base = result["best_us"] if base is None else base
        extra = {k: result[k] for k in ("tracemalloc_peak_mb", "maxrss_mb", "maxrss_growth_mb")}
        extra["repeats"] = repeats
        extra["warmup_and_tracemalloc"] = not light
        rows.append(Row("scaling", f"loopkin chain ({ARM}, N={n:.0e})", f"loopkin chain ({ARM}, N=1e+03)",
                        result["best_us"], result["best_us"] / base, result["median_us"], n, extra))  # fmt: skip
    return rows


if __name__ == "__main__":
    if len(sys.argv) in (4, 5) and sys.argv[1] == "--child":
        print(json.dumps(child(int(sys.argv[2]), int(sys.argv[3]), light=sys.argv[4:] == ["--light"])))
    else:
        sys.exit("usage: bench_scaling.py --child N REPEATS [--light] (run the benchmarks with benchmarks/run.py)")
