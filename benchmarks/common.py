"""Shared pieces of the benchmarks: the paper's plan, the timer, result rows and the machine description.

Timing: every subject and its baseline run in the same process, interleaved (subject, baseline, subject, …) after
one untimed warm-up each, so that load on the shared machine hits both alike. The figure reported is the best
(minimum) of the repeats, the least noisy estimate of the cost on a machine where other work only ever adds time;
the median is kept beside it in the JSON.
"""

from __future__ import annotations

import math
import os
import platform
import statistics
import sys
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from importlib import metadata
from typing import Any

from loopkin import plan_loop
from loopkin.trajectory import LoopTrajectory

#: Table 1 of the paper: B, M, E [m], Δ = 0.02 m, v_max = 0.25 m/s, sampled every 1 ms (815 samples).
PAPER_CORNER = ((0.5, 0.5, 1.0), (0.54, 0.53, 1.0), (0.54, 0.5, 1.0))
PAPER_DT = 0.001  # [s]


def paper_plan() -> LoopTrajectory:
    return plan_loop(*PAPER_CORNER, vmax=0.25, delta=0.02)


@dataclass
class Row:
    """One result: ``subject`` timed against ``baseline`` (None for a baseline itself); ``per_sample_us`` is the
    best of the repeats [µs per sample]; ``ratio`` = subject / baseline (None without a baseline)."""

    benchmark: str
    subject: str
    baseline: str | None
    per_sample_us: float
    ratio: float | None
    median_us: float | None = None
    samples: int | None = None
    extra: dict[str, Any] = field(default_factory=dict)

    def as_json(self) -> dict[str, Any]:
        """The row flat, NaN (a peer that is not installed) as null."""
        out = asdict(self)
        out.update(out.pop("extra"))
        return {k: None if isinstance(v, float) and math.isnan(v) else v for k, v in out.items()}


@dataclass
class Timing:
    """Per-repeat wall times [s] of one callable over ``samples`` samples, and what its last call returned."""

    times: list[float]
    samples: int
    result: Any = None

    @property
    def best_us(self) -> float:
        return min(self.times) / self.samples * 1e6

    @property
    def median_us(self) -> float:
        return statistics.median(self.times) / self.samples * 1e6


def time_interleaved(
    subjects: dict[str, Callable[[], Any]],
    samples: int,
    repeats: int,
    warmups: dict[str, Callable[[], Any]] | None = None,
) -> dict[str, Timing]:
    """Time every callable ``repeats`` times, interleaved, after one untimed warm-up call each (``warmups[name]``
    instead, where given: a shorter run for the slow peers)."""
    for name, fn in subjects.items():
        (warmups or {}).get(name, fn)()
    times: dict[str, list[float]] = {name: [] for name in subjects}
    results: dict[str, Any] = {}
    clock = time.perf_counter
    for _ in range(repeats):
        for name, fn in subjects.items():
            start = clock()
            results[name] = fn()
            times[name].append(clock() - start)
    return {name: Timing(t, samples, results[name]) for name, t in times.items()}


def ratio(subject: float, baseline: float) -> float:
    return subject / baseline if baseline > 0.0 else float("inf")


def _cpu_model() -> str:
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as info:
            for line in info:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def _version(dist: str) -> str | None:
    try:
        return metadata.version(dist)
    except metadata.PackageNotFoundError:
        return None


def machine() -> dict[str, Any]:
    """CPU, cores, OS, Python and the versions of every library the benchmarks touch."""
    affinity = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else None
    libraries = [
        "loopkin",
        "pin",
        "numpy",
        "scipy",
        "roboticstoolbox-python",
        "spatialmath-python",
        "ikpy",
        "pytracik",
        "ik-geo",
        "eaik",
    ]
    return {
        "cpu": _cpu_model(),
        "cores": os.cpu_count(),
        "cores_usable": affinity,
        "os": platform.platform(),
        "python": sys.version.split()[0],
        "versions": {name: _version(name) for name in libraries},
        "timer": "best (minimum) of interleaved repeats after one warm-up; median also given",
    }
