"""Benchmark 6: the torque stage and the whole chain with every core busy, against the same work idle.

What a service with one worker per core, or a sweep, does to itself: one busy process (a pure-Python spin loop) per
usable core, each pinned to its own core, runs beside the timing. Each subject is timed without them ("idle": the
machine's other work still runs, see the load average in the JSON) and with them, in the same process, one subject
at a time, idle and loaded alternating in rounds. Subjects: ``rnea_torques`` with its default (one thread), the
whole chain (``chain_once``), and, for contrast, ``rnea_torques(num_threads=2)`` (OpenMP threads competing with the
busy processes for the same cores).

The ratio is loaded / idle of the **process CPU time** per sample (all threads of the process; best of the repeats,
each a batch of calls lasting at least :data:`BATCH_SECONDS` idle): the work the call does, which the busy
processes can only add to (caches, memory bandwidth, OpenMP threads spinning at a barrier while a sibling waits for
its core; the 2-thread row therefore moves with whatever else the machine runs). Wall-clock time is in the JSON
beside it (``wall_ratio``, ``wall_median_ratio``, the same batches): the CPU share the scheduler gives, about half a
core for a thread that shares its core with a busy process (2×), not a property of the code. Before run N (NOTES.md)
the ratio was the best wall time of single calls, interleaved, and came out 1.0 or ~1.95 from run to run: this
kernel (CONFIG_HZ=250) preempts on 4 ms ticks and the 8 138-sample torque call takes ~4.2 ms, so the best call
either fitted in one time slot or never did. Target: the torque stage and the chain within 1.5× of idle.
"""

from __future__ import annotations

import math
import os
import subprocess
import sys
import time
from collections.abc import Callable
from functools import partial
from typing import Any

from bench_chain import chain_once
from common import PAPER_DT, Row, Timing, paper_plan, ratio
from loopkin.dynamics import rnea_torques
from loopkin.pipeline import solve_arm
from loopkin.robots import load_arm

_SPIN = "while True: pass"


def _busy(count: int) -> list[subprocess.Popen[bytes]]:
    """Start ``count`` spinning processes (this benchmark's own; stopped by :func:`_stop`), pinned one per usable
    core where the OS allows it, so that every core has exactly one (no core is left free by the placement)."""
    procs = [subprocess.Popen([sys.executable, "-c", _SPIN]) for _ in range(count)]
    if hasattr(os, "sched_setaffinity"):
        for proc, cpu in zip(procs, sorted(os.sched_getaffinity(0)), strict=False):
            os.sched_setaffinity(proc.pid, {cpu})
    return procs


def _stop(procs: list[subprocess.Popen[bytes]]) -> None:
    for proc in procs:
        proc.terminate()
    for proc in procs:
        proc.wait(timeout=10)


#: Each repeat is a batch of calls lasting at least this long [s] idle: ten 4 ms scheduler ticks, so that a call's
#: fit into one time slot does not decide the figure.
BATCH_SECONDS = 0.04


def time_batches(fn: Callable[[], Any], calls: int, samples: int, repeats: int) -> tuple[Timing, Timing]:
    """(process CPU time, wall time) of ``repeats`` batches of ``calls`` calls of ``fn`` after one untimed call, per
    ``samples`` samples of one call."""
    fn()
    cpu, wall = [], []
    for _ in range(repeats):
        c, w = time.process_time(), time.perf_counter()
        for _ in range(calls):
            fn()
        wall.append(time.perf_counter() - w)
        cpu.append(time.process_time() - c)
    return Timing(cpu, samples * calls), Timing(wall, samples * calls)


def run(quick: bool) -> list[Row]:
    plan = paper_plan()
    samples = plan.sample_uniform(PAPER_DT / 10)  # 8 138 samples: the torque stage is its batched call
    arm = load_arm("anthropomorphic")
    m = solve_arm(plan, samples, arm, validate=False).motion
    model, data = arm.model, arm.model.createData()
    n = len(samples)
    chain_n = len(plan.sample_uniform(PAPER_DT))
    subjects = {  # name: (call, samples per call)
        "rnea_torques, 1 thread (default)": (partial(rnea_torques, model, data, m.q, m.qd, m.qdd), n),
        "rnea_torques, 2 threads": (partial(rnea_torques, model, data, m.q, m.qd, m.qdd, num_threads=2), n),
        "loopkin chain (anthropomorphic)": (partial(chain_once, plan, arm), chain_n),
    }
    repeats, rounds = (4, 2) if quick else (8, 4)
    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (os.cpu_count() or 1)
    calls: dict[str, int] = {}
    for name, (fn, _) in subjects.items():  # batch sizes from the idle call time (best of 3), the same in both phases
        fn()
        best = math.inf
        for _ in range(3):
            start = time.perf_counter()
            fn()
            best = min(best, time.perf_counter() - start)
        calls[name] = max(1, math.ceil(BATCH_SECONDS / best))
    # Idle and loaded alternate ``rounds`` times (a neighbour's burst on the shared machine then hits one round of
    # one phase, not the whole phase); each subject's repeats of a phase are pooled over the rounds.
    times = {(phase, name): ([], []) for phase in ("idle", "loaded") for name in subjects}
    loads: dict[str, list[float]] = {"idle": [], "loaded": []}
    for _ in range(rounds):
        for phase in ("idle", "loaded"):
            procs = _busy(cores) if phase == "loaded" else []
            try:
                if procs:
                    time.sleep(0.5)  # let them reach full speed
                loads[phase].append(os.getloadavg()[0])
                # One subject at a time, not interleaved: after a 2-thread call its OpenMP worker spins on for a
                # while, which the next subject's CPU time would count (and it slows a 1-thread call after it).
                for name, (fn, count) in subjects.items():
                    cpu, wall = time_batches(fn, calls[name], count, repeats)
                    times[phase, name][0].extend(cpu.times)
                    times[phase, name][1].extend(wall.times)
                    time.sleep(0.1)
            finally:
                _stop(procs)
    phases = {
        phase: (
            {
                name: (
                    Timing(times[phase, name][0], count * calls[name]),
                    Timing(times[phase, name][1], count * calls[name]),
                )
                for name, (_, count) in subjects.items()
            },
            max(loads[phase]),
        )
        for phase in ("idle", "loaded")
    }
    rows = []
    for name, (_, count) in subjects.items():
        (idle, idle_wall), (loaded, loaded_wall) = phases["idle"][0][name], phases["loaded"][0][name]
        extra = {
            "busy_processes": cores,
            "rounds": rounds,
            "loadavg_idle": phases["idle"][1],
            "loadavg_loaded": phases["loaded"][1],
            "idle_median_us": idle.median_us,
            "calls_per_repeat": calls[name],
            "statistic": "process CPU time",
            "wall_us": loaded_wall.best_us,
            "idle_wall_us": idle_wall.best_us,
            "wall_ratio": ratio(loaded_wall.best_us, idle_wall.best_us),
            "wall_median_ratio": ratio(loaded_wall.median_us, idle_wall.median_us),
        }
        extra["note"] = (
            f"CPU time; wall clock {extra['wall_ratio']:.2f} (best), {extra['wall_median_ratio']:.2f} (median)"
        )
        rows.append(
            Row(
                "under load",
                f"{name}, {cores} busy processes",
                f"{name}, idle",
                loaded.best_us,
                ratio(loaded.best_us, idle.best_us),
                loaded.median_us,
                count,
                extra,
            )
        )
        rows.append(Row("under load", f"{name}, idle", None, idle.best_us, None, idle.median_us, count))
    return rows
