"""Benchmark 6: the torque stage and the whole chain with every core busy, against the same work idle.

What a service with one worker per core, or a sweep, does to itself: one busy process (a pure-Python spin loop) per
usable core runs beside the timing. Each subject is timed first without them ("idle": the machine's other work
still runs, see the load average in the JSON), then with them, in the same process; the ratio is loaded / idle per
sample. Subjects: ``rnea_torques`` with its default (one thread), the whole chain (``chain_once``), and, for
contrast, ``rnea_torques(num_threads=2)`` (OpenMP threads competing with the busy processes for the same cores).
Target: the torque stage and the chain within 1.5× of idle.
"""

from __future__ import annotations

import os
import subprocess
import sys
import time
from functools import partial

from bench_chain import chain_once
from common import PAPER_DT, Row, paper_plan, ratio, time_interleaved
from loopkin.dynamics import rnea_torques
from loopkin.pipeline import solve_arm
from loopkin.robots import load_arm

_SPIN = "while True: pass"


def _busy(count: int) -> list[subprocess.Popen[bytes]]:
    """Start ``count`` spinning processes (this benchmark's own; stopped by :func:`_stop`)."""
    return [subprocess.Popen([sys.executable, "-c", _SPIN]) for _ in range(count)]


def _stop(procs: list[subprocess.Popen[bytes]]) -> None:
    for proc in procs:
        proc.terminate()
    for proc in procs:
        proc.wait(timeout=10)


def run(quick: bool) -> list[Row]:
    plan = paper_plan()
    samples = plan.sample_uniform(PAPER_DT / 10)  # 8 137 samples: the torque stage is its batched call
    arm = load_arm("anthropomorphic")
    m = solve_arm(plan, samples, arm, validate=False).motion
    model, data = arm.model, arm.model.createData()
    n = len(samples)
    chain_n = len(plan.sample_uniform(PAPER_DT))
    torque = {
        "rnea_torques, 1 thread (default)": partial(rnea_torques, model, data, m.q, m.qd, m.qdd),
        "rnea_torques, 2 threads": partial(rnea_torques, model, data, m.q, m.qd, m.qdd, num_threads=2),
    }
    chain = {"loopkin chain (anthropomorphic)": partial(chain_once, plan, arm)}
    repeats = 15 if quick else 61
    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (os.cpu_count() or 1)
    phases = {}
    for phase in ("idle", "loaded"):
        procs = _busy(cores) if phase == "loaded" else []
        try:
            if procs:
                time.sleep(0.5)  # let them reach full speed
            load = os.getloadavg()[0]
            phases[phase] = (time_interleaved(torque, n, repeats), time_interleaved(chain, chain_n, repeats), load)
        finally:
            _stop(procs)
    rows = []
    for group, count in ((0, n), (1, chain_n)):
        for name in torque if group == 0 else chain:
            idle, loaded = phases["idle"][group][name], phases["loaded"][group][name]
            extra = {"busy_processes": cores, "loadavg_idle": phases["idle"][2], "loadavg_loaded": phases["loaded"][2],
                     "idle_median_us": idle.median_us}  # fmt: skip
            rows.append(Row("under load", f"{name}, {cores} busy processes", f"{name}, idle", loaded.best_us,
                            ratio(loaded.best_us, idle.best_us), loaded.median_us, count, extra))  # fmt: skip
            rows.append(Row("under load", f"{name}, idle", None, idle.best_us, None, idle.median_us, count))
    return rows
