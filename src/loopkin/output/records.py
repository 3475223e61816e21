"""Plain-data views of loopkin results: the JSON documents and CSV tables other tools read."""

from __future__ import annotations

from typing import IO, Any

import numpy as np

from loopkin.checks import FloatArray
from loopkin.trajectory import SEGMENTS, CartesianSamples, LoopTrajectory


def plan_record(plan: LoopTrajectory) -> dict[str, Any]:
    """The ``loopkin plan --json`` document: geometry, timing and lengths in SI units (m, s, rad)."""
    g, tm = plan.geometry, plan.timing
    return {
        "geometry": {
            **{name: getattr(g, name).tolist() for name in ("B", "M", "E", "O1", "T1", "T2")},
            "R": g.R,
            "delta": g.delta,
            "beta": g.beta,
            "beta_b": g.beta_b,
        },
        "timing": {
            name: getattr(tm, name)
            for name in ("t_BM", "t_MT1", "t_A", "t_T2M", "t_ME", "p_BM", "p_ME", "tau", "t_e", "t_M1", "t_M2")
        },
        "lengths": {"BM": g.ds_BM, "MT1": g.ds_MT1, "arc": g.arc, "T2M": g.ds_T2M, "ME": g.ds_ME, "total": g.total},
    }


def write_table(handle: IO[str], header: list[str], columns: list[FloatArray], segment: Any = None) -> None:
    """Write rows of float ``columns`` (each (N,)) as CSV; ``segment`` (N,) indices go in as names after ``t``."""
    data = np.column_stack(columns)
    handle.write(",".join(header) + "\n")
    rows = np.char.mod("%.15g", data)
    if segment is not None:
        names = np.asarray(SEGMENTS)[segment]
        rows = np.column_stack([rows[:, :1], names, rows[:, 1:]])
    handle.write("\n".join(",".join(row) for row in rows))
    handle.write("\n")


PLAN_CSV_HEADER = ["t", "segment", "x", "y", "z", "vx", "vy", "vz", "ax", "ay", "az", "jx", "jy", "jz"]


def write_plan_csv(handle: IO[str], samples: CartesianSamples) -> None:
    """One row per sample with :data:`PLAN_CSV_HEADER`."""
    s = samples
    columns = [s.t, *s.position.T, *s.velocity.T, *s.acceleration.T, *s.jerk.T]
    write_table(handle, PLAN_CSV_HEADER, columns, segment=s.segment)
