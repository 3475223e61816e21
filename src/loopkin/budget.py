"""The memory budget of one request: estimated before the work starts, refused when it would not fit.

One rule for the CLI, the HTTP service and the study. Before a request samples, solves, fits or simulates anything,
its peak memory is estimated from its sizes (samples along the path × arms × joints, grid points × RK4 steps ×
workers) and compared with the budget; a request over it raises :class:`OverBudget` (an
:class:`~loopkin.errors.InvalidInput`: the CLI exits 2, HTTP answers 413) naming the parameter and the largest (or,
for a period, the smallest) value that would fit. The estimate also counts the request's work (IK solves, RK4
steps), reported in the message.

The budget (:class:`Budget`) is :data:`DEFAULT_MAX_MEMORY` = 4 GiB per request, sized for a 24 GiB machine where a
few requests or a sweep run side by side; ``--max-memory SIZE`` (CLI) or the environment variable
:data:`ENVIRONMENT` (``LOOPKIN_MAX_MEMORY``, CLI and service) sets another: bytes, or a number with a unit ``K``,
``M``, ``G``, ``T`` (powers of 1024, ``GiB`` and ``GB`` alike), e.g. ``8G``. The option beats the variable.

Calibration (peak RSS in a fresh process, after a warm-up of the same kind and with the peak reset by
``/proc/self/clear_refs``, so that the interpreter, the libraries and the arm models already loaded are not
counted; tests/test_budget.py measures each case again and requires measured ≤ estimate ≤ 3 × measured):

- a plan's samples (``plan --csv``): 147 B per sample measured (the paper's path, dt = 2 µs) →
  :data:`PLAN_SAMPLE_BYTES` = 200 (ratio 1.36);
- solving (IK, q̇, q̈, τ, checks; every arm's solution is kept), with the plan: 781 B per sample on the 3-joint
  anthropomorphic arm, 1 058 B on the 6-joint UR5 → 200 + :data:`ARM_SAMPLE_BYTES` + :data:`JOINT_SAMPLE_BYTES` ×
  joints per arm = 200 + 200 + 220 × nv (1 060 and 1 720 B: ratios 1.36 and 1.63);
- a fit (``fit``, ``compare``: the arms and strategies are fitted one after the other, nothing kept between them):
  912 B per sample (3 joints), 1 526 B (UR5) → 300 + 250 × nv (1 050 and 1 800 B: ratios 1.15 and 1.18);
- the tracking study: one evaluation 1 233 B per RK4 step (3 joints) → (400 + 400 × nv) × :data:`STEP_MARGIN`
  (2 000 B: ratio 1.62); a LocalCluster worker process is 207 MiB after evaluating the paper's arms →
  :data:`WORKER_BYTES` = 320 MiB; each grid point costs the client :data:`POINT_BYTES`; a worker holds ~9 of the
  client's file descriptors (24 for one worker, 51 for four), counted as :data:`WORKER_FILES` against
  ``RLIMIT_NOFILE``.

The estimate ignores what the process already holds (interpreter, Pinocchio, the arm models: ~130-190 MB).
"""

from __future__ import annotations

import math
import os
import re
import resource
from collections.abc import Sequence
from dataclasses import dataclass

from loopkin.errors import TooManySamples

#: Bytes in a GiB.
GIB = 1 << 30
#: The default budget of one request [bytes].
DEFAULT_MAX_MEMORY = 4 * GIB
#: The environment variable that sets the budget (a size, as :func:`parse_size` reads it).
ENVIRONMENT = "LOOPKIN_MAX_MEMORY"
#: Bytes per sample of a plan (t, segment, position, velocity, acceleration, jerk, distance, and the temporaries).
PLAN_SAMPLE_BYTES = 200
#: Bytes per sample and arm of a solved motion: a fixed part and a part per joint.
ARM_SAMPLE_BYTES = 200
JOINT_SAMPLE_BYTES = 220
#: Bytes per fit sample: a fixed part and a part per joint (one fit at a time).
FIT_SAMPLE_BYTES = 300
FIT_JOINT_SAMPLE_BYTES = 250
#: Bytes per RK4 step of one tracking-study evaluation: a fixed part and a part per joint.
STEP_BYTES = 400
JOINT_STEP_BYTES = 400
#: How many more steps than duration / step a simulation may take (its step is shrunk where a stiff joint mode
#: needs it: 1.05 measured on the SCARA at stiffness ×4).
STEP_MARGIN = 1.25
#: One LocalCluster worker process with loopkin and the arms loaded [bytes].
WORKER_BYTES = 320 << 20
#: What one grid point costs the client of a sweep (the point, its row, the table it is written into) [bytes].
POINT_BYTES = 4096
#: File descriptors the client holds per LocalCluster worker (measured ~9), and those it keeps for itself.
WORKER_FILES = 16
OWN_FILES = 64
#: Joints assumed for an arm whose count is not known before it is loaded (a URDF).
DEFAULT_JOINTS = 7

_UNITS = {"": 1, "K": 1 << 10, "M": 1 << 20, "G": 1 << 30, "T": 1 << 40}
_SIZE = re.compile(r"^\s*([0-9]*\.?[0-9]+(?:[eE][+-]?[0-9]+)?)\s*([KMGT]?)(?:I?B)?\s*$", re.IGNORECASE)


class OverBudget(TooManySamples):
    """A request would need more memory than the budget allows. ``estimate`` and ``limit`` [bytes]; the message
    names the parameter and the largest value that fits."""

    def __init__(self, parameter: str, problem: str, valid: str, *, estimate: float, limit: int) -> None:
        super().__init__(parameter, problem, valid, related=("max_memory",))
        self.estimate = estimate
        self.limit = limit


def parse_size(parameter: str, text: str) -> int:
    """A size in bytes from ``text``: a number with an optional unit K, M, G, T (powers of 1024; ``KiB``, ``KB``
    alike), e.g. ``4G``, ``512MiB``, ``1e9``; :class:`~loopkin.errors.InvalidInput` naming ``parameter`` else.

    Example: ``parse_size("max_memory", "8G") == 8 * 2**30``.
    """
    from loopkin.errors import InvalidInput

    match = _SIZE.match(str(text))
    valid = "a size in bytes, or with a unit K, M, G or T (powers of 1024), e.g. 4G"
    if match is None:
        raise InvalidInput(parameter, f"{text!r} is not a size", valid)
    value = float(match.group(1)) * _UNITS[match.group(2).upper()]
    if not (math.isfinite(value) and value >= 1 << 20):
        raise InvalidInput(parameter, f"{text!r} is below 1 MiB", valid)
    return int(value)


def size_text(nbytes: float) -> str:
    """``nbytes`` for a message: ``3.2 GiB``, ``512 MiB``."""
    for unit, scale in (("TiB", 1 << 40), ("GiB", 1 << 30), ("MiB", 1 << 20), ("KiB", 1 << 10)):
        if nbytes >= scale:
            return f"{nbytes / scale:.3g} {unit}"
    return f"{nbytes:.0f} B"


@dataclass(frozen=True)
class Budget:
    """The memory one request may take: ``max_memory`` [bytes] (module docstring).

    Example: ``Budget.resolve(None).max_memory == DEFAULT_MAX_MEMORY`` (``LOOPKIN_MAX_MEMORY`` unset).
    """

    max_memory: int = DEFAULT_MAX_MEMORY

    @classmethod
    def resolve(cls, max_memory: str | int | None = None) -> Budget:
        """The budget of ``max_memory`` (bytes, or a size text), else of :data:`ENVIRONMENT`, else the default.

        Raises :class:`~loopkin.errors.InvalidInput` naming ``max_memory`` for a size that cannot be read."""
        if max_memory is None:
            text = os.environ.get(ENVIRONMENT)
            return cls(DEFAULT_MAX_MEMORY if text is None or not text.strip() else parse_size(ENVIRONMENT, text))
        return cls(parse_size("max_memory", str(max_memory)))

    def _refuse(self, parameter: str, what: str, estimate: float, valid: str) -> OverBudget:
        return OverBudget(
            parameter,
            f"{what} would need about {size_text(estimate)}, over the memory budget of {size_text(self.max_memory)}",
            f"{valid}, or a larger memory budget",
            estimate=estimate,
            limit=self.max_memory,
        )

    def check_samples(self, duration: float, dt: float, joints: Sequence[int]) -> float:
        """Refuse sampling a plan of ``duration`` [s] every ``dt`` [s] and solving arms of ``joints`` (one count per
        arm; none: the plan alone) when it would not fit; returns the estimate [bytes]. The message names ``dt``
        and the smallest period that fits."""
        if not (math.isfinite(dt) and dt > 0 and math.isfinite(duration)):
            return 0.0  # the planner refuses these with its own words
        per_sample = PLAN_SAMPLE_BYTES + sum(ARM_SAMPLE_BYTES + JOINT_SAMPLE_BYTES * n for n in joints)
        samples = duration / dt + 1
        estimate = samples * per_sample
        if estimate > self.max_memory:
            smallest = duration / max(self.max_memory / per_sample - 1, 1.0)
            arms = f" for {len(joints)} arm(s) ({samples * len(joints):.3g} IK solves)" if joints else ""
            raise self._refuse(
                "dt",
                f"dt={dt:g} s gives {samples:.3g} samples over {duration:.6g} s{arms}, which",
                estimate,
                f"dt >= {_up(smallest):.3g} s",
            )
        return estimate

    def check_rate(self, duration: float, rate: float, joints: Sequence[int]) -> float:
        """:meth:`check_samples` for a plan of ``duration`` [s] resampled at ``rate`` [Hz] (a controller's), the
        message naming ``rate`` and the highest rate that fits."""
        try:
            return self.check_samples(duration, 1.0 / rate, joints)
        except OverBudget as error:
            per_sample = PLAN_SAMPLE_BYTES + sum(ARM_SAMPLE_BYTES + JOINT_SAMPLE_BYTES * n for n in joints)
            highest = max(self.max_memory / per_sample - 1, 1.0) / duration
            raise self._refuse(
                "rate",
                f"{rate:g} Hz gives {duration * rate + 1:.3g} samples over {duration:.6g} s, which",
                error.estimate,
                f"rate <= {_down(highest):.3g} Hz",
            ) from None

    def check_fit(self, samples: int, joints: Sequence[int], fits: int = 1) -> float:
        """Refuse ``fits`` fits of ``samples`` along the path on each of the arms of ``joints`` (one after the
        other) when one would not fit; returns the estimate [bytes]. The message names ``fit_samples`` and the most
        that fit."""
        per_sample = FIT_SAMPLE_BYTES + FIT_JOINT_SAMPLE_BYTES * max(joints, default=DEFAULT_JOINTS)
        estimate = float(samples) * per_sample
        if estimate > self.max_memory:
            most = int(self.max_memory // per_sample)
            work = float(samples) * max(len(joints), 1) * fits
            raise self._refuse(
                "fit_samples",
                f"{samples} samples along the path ({work:.3g} IK solves in all)",
                estimate,
                f"at most {most} samples",
            )
        return estimate

    def check_study(
        self, points: int, duration: float, step: float, joints: int, workers: int, *, largest_step: float = math.inf
    ) -> float:
        """Refuse a sweep of ``points`` grid points, the longest simulating ``duration`` [s] in RK4 steps of at most
        ``step`` [s] (which may be at most ``largest_step``) on an arm of ``joints``, on ``workers`` worker processes
        of this machine (0: an existing cluster's, not counted), when it would not fit in memory or in the file
        descriptors the workers need; returns the estimate [bytes]. The message names ``points`` (the grid),
        ``workers``, ``step`` (or ``vmax``, when no allowed step fits the slowest loop) and the largest (for
        ``step`` the smallest) value that fits."""
        grid = float(points) * POINT_BYTES
        if grid > self.max_memory / 2:
            most = int(self.max_memory / 2 // POINT_BYTES)
            raise self._refuse(
                "points",
                f"a grid of {points:.3g} points",
                grid,
                f"at most {most} points (arms × radius × vmax × stiffness)",
            )
        per_step = STEP_BYTES + JOINT_STEP_BYTES * joints
        steps = duration / step * STEP_MARGIN if duration > 0 and step > 0 else 0.0
        per_worker = WORKER_BYTES + steps * per_step
        estimate = grid + max(workers, 1) * per_worker
        spare = self.max_memory - grid
        if estimate > self.max_memory and workers > 1 and spare >= per_worker:
            raise self._refuse(
                "workers",
                f"{workers} workers of about {size_text(per_worker)} each",
                estimate,
                f"at most {int(spare // per_worker)} workers",
            )
        if estimate > self.max_memory:
            room = (spare / max(workers, 1) - WORKER_BYTES) / per_step
            smallest = duration * STEP_MARGIN / room if room > 0 else math.inf
            what = (
                f"{steps:.3g} RK4 steps per simulation ({duration:.3g} s at step {step:g} s) on "
                f"{max(workers, 1)} worker(s)"
            )
            if smallest > largest_step:
                raise self._refuse(
                    "vmax",
                    f"the slowest loop, {what},",
                    estimate,
                    f"faster speeds or smaller loops (at step {largest_step:g} s at most "
                    f"{room * largest_step / STEP_MARGIN:.3g} s of motion)",
                )
            valid = f"step >= {_up(smallest):.3g} s" if room > 0 else "fewer workers"
            raise self._refuse("step", what, estimate, valid)
        soft, _ = resource.getrlimit(resource.RLIMIT_NOFILE)
        if workers and soft != resource.RLIM_INFINITY and OWN_FILES + workers * WORKER_FILES > soft:
            most = max(1, (soft - OWN_FILES) // WORKER_FILES)
            raise TooManySamples(
                "workers",
                f"{workers} worker processes need about "
                f"{OWN_FILES + workers * WORKER_FILES} file descriptors, over this process's "
                f"limit of {soft}",
                f"at most {most} workers (or a higher ulimit -n)",
            )
        return estimate


def current(budget: Budget | None) -> Budget:
    """``budget``, or when None the budget of the environment (:meth:`Budget.resolve`)."""
    return Budget.resolve() if budget is None else budget


def _down(value: float) -> float:
    """``value`` rounded down in its third significant digit (so that the printed bound fits)."""
    if value <= 0 or not math.isfinite(value):
        return value
    scale = 10.0 ** (math.floor(math.log10(value)) - 2)
    return float(math.floor(value / scale) * scale)


def _up(value: float) -> float:
    """``value`` rounded up in its third significant digit (so that the printed bound fits)."""
    if value <= 0 or not math.isfinite(value):
        return value
    scale = 10.0 ** (math.floor(math.log10(value)) - 2)
    return float(math.ceil(value / scale) * scale)
