"""Benchmark 4: the whole chain (anthropomorphic arm) for N = 1e3, 1e4, 1e5 and 1e6 samples of the paper's plan.

- time: in this process, every N in turn, in ROUNDS rounds (so that a slow spell of the shared machine hits all
  sizes alike), best of the repeats over all rounds after one warm-up per N;
- peak memory: each N in a fresh Python subprocess (``python bench_scaling.py --child N``), so that one size's
  memory does not leak into the next, two ways: ``tracemalloc``'s peak over one chain run (every numpy buffer and
  Python object the chain allocates, measured from zero when the run starts; skipped by ``--quick`` at 1e6), and
  the process's peak resident memory (``VmHWM``, interpreter and libraries included; "maxrss" in the table) with
  its growth over the resident size before the run.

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
#: N → (quick, full) repeats per round.
SIZES = {1_000: (5, 41), 10_000: (5, 15), 100_000: (2, 3), 1_000_000: (1, 1)}
#: Rounds over all sizes in a full run.
ROUNDS = 3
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


def _chain(n: int) -> Any:
    plan = paper_plan()
    arm = load_arm(ARM)
    t = np.linspace(0.0, plan.timing.t_e, n)

    def chain() -> None:
        solve_arm(plan, plan.sample(t), arm, validate=False)

    return chain


def child(n: int, light: bool = False) -> dict[str, Any]:
    """Peak memory of one chain run at ``n`` samples in this (fresh) process; ``light``: no tracemalloc run."""
    chain = _chain(n)
    rss_before = _memory_mb("VmRSS")
    traced_peak = None
    if light:
        chain()
    else:
        tracemalloc.start()
        chain()
        traced_peak = tracemalloc.get_traced_memory()[1] / 2**20
        tracemalloc.stop()
    maxrss = _memory_mb("VmHWM")
    return {"n": n, "tracemalloc_peak_mb": traced_peak, "maxrss_mb": maxrss, "maxrss_growth_mb": maxrss - rss_before}


def run(quick: bool) -> list[Row]:
    chains = {n: _chain(n) for n in SIZES}
    times: dict[int, list[float]] = {n: [] for n in SIZES}
    for n, chain in chains.items():
        if not (quick and n >= QUICK_LIGHT_FROM):
            chain()  # warm-up
    for _ in range(1 if quick else ROUNDS):
        for n, (quick_repeats, full_repeats) in SIZES.items():
            for _ in range(quick_repeats if quick else full_repeats):
                start = time.perf_counter()
                chains[n]()
                times[n].append((time.perf_counter() - start) / n * 1e6)
    rows: list[Row] = []
    base = min(times[min(SIZES)])
    for n in SIZES:
        light = quick and n >= QUICK_LIGHT_FROM
        out = subprocess.run(
            [sys.executable, str(Path(__file__).resolve()), "--child", str(n), *(["--light"] * light)],
            check=True,
            capture_output=True,
            text=True,
        )
        extra = json.loads(out.stdout.strip().splitlines()[-1])
        del extra["n"]
        extra["runs"] = len(times[n])
        best = min(times[n])
        rows.append(
            Row(
                "scaling",
                f"loopkin chain ({ARM}, N={n:.0e})",
                f"loopkin chain ({ARM}, N=1e+03)",
                best,
                best / base,
                float(np.median(times[n])),
                n,
                extra,
            )
        )
    return rows


if __name__ == "__main__":
    if len(sys.argv) in (3, 4) and sys.argv[1] == "--child":
        print(json.dumps(child(int(sys.argv[2]), light=sys.argv[3:] == ["--light"])))
    else:
        sys.exit("usage: bench_scaling.py --child N [--light] (run the benchmarks with benchmarks/run.py)")
