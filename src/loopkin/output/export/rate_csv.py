"""The solve CSV (:func:`loopkin.output.records.write_solve_csv`) at a controller rate: the plan solved again at
``1 / rate`` (:func:`loopkin.output.export.resample`), one row per sample, the last row at t_e."""

from __future__ import annotations

from pathlib import Path

from loopkin.inputs import as_positive
from loopkin.output.files import atomic_write
from loopkin.output.records import write_solve_csv
from loopkin.pipeline import ArmSolution

#: The highest rate accepted [Hz]: 10 kHz, beyond any joint controller (and within the plan's sample budget).
MAX_RATE = 10_000.0


def rate_period(rate: float) -> float:
    """The sample period [s] of ``rate`` [Hz], checked to be in (0, :data:`MAX_RATE`]."""
    from loopkin.errors import InvalidInput

    rate = as_positive("rate", rate, "Hz")
    if rate > MAX_RATE:
        raise InvalidInput("rate", f"{rate:g} Hz", f"a rate in (0, {MAX_RATE:g}] Hz")
    return 1.0 / rate


def write_rate_csv(path: Path, solution: ArmSolution, *, overwrite: bool = False) -> Path:
    """Write the solve CSV of ``solution`` (already solved at the controller rate) to ``path`` atomically."""
    return atomic_write(path, lambda handle: write_solve_csv(handle, solution), parameter="out", overwrite=overwrite)
