"""Plain-data views of loopkin results: the JSON documents and CSV tables other tools read."""

from __future__ import annotations

from collections.abc import Iterator
from typing import IO, Any

import numpy as np

from loopkin.inputs import FloatArray
from loopkin.paths.plan import Plan
from loopkin.trajectory import SEGMENTS, CartesianSamples


def plan_record(plan: Plan) -> dict[str, Any]:
    """The ``loopkin plan --json`` document, in SI units (m, s, rad), as the plan's view writes it
    (:meth:`loopkin.paths.plan.Plan.record`): the paper's loop its geometry, timing and lengths
    (:func:`loopkin.trajectory.loop_record`), a polyline its waypoints, corners and segments."""
    return plan.record()


def table_chunks(
    header: list[str], columns: list[FloatArray], segment: Any = None, rows: int = 4096, names: Any = SEGMENTS
) -> Iterator[str]:
    """CSV text of float ``columns`` (each (N,)) in pieces: the header line, then ``rows`` rows at a time;
    ``segment`` (N,) indices into ``names`` go in as names after ``t``. Joined, the pieces are
    :func:`write_table`'s file.

    Numbers are written with ``%.15g`` by Python's ``%``, one row at a time, so that an interrupt (Ctrl-C, SIGTERM)
    lands between two rows (``np.char.mod`` runs a whole array in one C call and swallows a KeyboardInterrupt raised
    inside it: a Ctrl-C there was lost). It is also 3-5× faster than ``np.char.mod`` with the joins."""
    yield ",".join(header) + "\n"
    labels = None if segment is None else np.asarray(names, dtype=object)[segment]
    k = len(columns)
    n = len(columns[0]) if columns else 0
    cells = ["%.15g"] * k if labels is None else ["%.15g", "%s", *(["%.15g"] * (k - 1))]  # t, segment, the rest
    fmt = ",".join(cells) + "\n"
    for start in range(0, n, rows):
        part = slice(start, start + rows)
        block = np.column_stack([c[part] for c in columns]).tolist()
        if labels is not None:
            block = [[row[0], label, *row[1:]] for row, label in zip(block, labels[part].tolist(), strict=True)]
        yield "".join([fmt % tuple(row) for row in block])


def write_table(handle: IO[str], header: list[str], columns: list[FloatArray], segment: Any = None) -> None:
    """Write rows of float ``columns`` (each (N,)) as CSV; ``segment`` (N,) indices go in as names after ``t``."""
    handle.writelines(table_chunks(header, columns, segment))


PLAN_CSV_HEADER = ["t", "segment", "x", "y", "z", "vx", "vy", "vz", "ax", "ay", "az", "jx", "jy", "jz"]


def plan_csv_chunks(samples: CartesianSamples, rows: int = 4096) -> Iterator[str]:
    """The plan CSV (:data:`PLAN_CSV_HEADER`, one row per sample) in pieces of ``rows`` rows, header first."""
    s = samples
    columns = [s.t, *s.position.T, *s.velocity.T, *s.acceleration.T, *s.jerk.T]
    return table_chunks(PLAN_CSV_HEADER, columns, segment=s.segment, rows=rows, names=s.names)


def write_plan_csv(handle: IO[str], samples: CartesianSamples) -> None:
    """One row per sample with :data:`PLAN_CSV_HEADER`."""
    handle.writelines(plan_csv_chunks(samples))


def _joint_map(names: Any, values: Any) -> dict[str, float]:
    return {str(n): float(v) for n, v in zip(names, values, strict=True)}


def _bounds(names: Any, values: Any) -> dict[str, float | None]:
    """Joint → bound, None where the bound is unknown (inf: JSON has no infinity)."""
    return {str(n): (float(v) if np.isfinite(v) else None) for n, v in zip(names, values, strict=True)}


def orientation_record(solution: Any) -> dict[str, Any]:
    """The tool task of a solution: ``mode`` ("fixed", "axis", "free"), for fixed/axis the ``target`` world_R_tool
    (3×3, row-major) and its rotation vector ``target_rotation_vector`` [rad] (world frame), and where the arm has
    more joints than the task rows, ``held``: the joints the redundancy rule holds, joint → value [rad or m]."""
    task = getattr(solution, "task", None)
    held = (
        {} if task is None else {solution.arm.joint_names[v]: float(solution.joint_positions[0, v]) for v in task.held}
    )
    if task is None or task.mode == "free":
        return {"mode": "free", **({"held": held} if held else {})}
    import pinocchio as pin

    world = solution.arm.base_rotation @ task.rotation
    out = {"mode": task.mode, "target": world.tolist(), "target_rotation_vector": pin.log3(world).tolist()}
    return {**out, "held": held} if held else out


def solve_record(solution: Any) -> dict[str, Any]:
    """The ``loopkin solve --json`` document of one :class:`loopkin.pipeline.ArmSolution` (SI units). Joint
    positions are per joint (continuous joints as angles); ``orientation`` the tool task, ``ik`` the solver,
    ``locked`` the joints removed from the URDF model (joint → value)."""
    arm, m = solution.arm, solution.motion
    names = arm.joint_names
    t = m.t
    q = solution.joint_positions
    limits = arm.limits

    def peak(values: FloatArray) -> dict[str, dict[str, float]]:
        i = np.abs(values).argmax(axis=0)
        return {n: {"abs_max": float(abs(values[i[j], j])), "t": float(t[i[j]])} for j, n in enumerate(names)}

    return {
        "arm": arm.name,
        "urdf": str(arm.spec.urdf_path),
        "tool_frame": arm.spec.tool_frame,
        "base": np.asarray(arm.base.homogeneous).tolist(),
        "joints": list(names),
        "source": arm.spec.source,
        "locked": {str(k): float(v) for k, v in arm.spec.locked.items()},
        "orientation": orientation_record(solution),
        "ik": solution.ik,
        "branch": solution.branch,
        "checks": {c.name: c.record() for c in solution.checks},
        "passed": solution.passed,
        "peaks": {
            "q_min": _joint_map(names, q.min(axis=0)),
            "q_max": _joint_map(names, q.max(axis=0)),
            "qd": peak(m.qd),
            "qdd": peak(m.qdd),
            "tau": peak(solution.tau),
            "condition_number_max": float(solution.condition.max()),
        },
        "limits": {
            "position_lower": _bounds(names, limits.lower),
            "position_upper": _bounds(names, limits.upper),
            "velocity": _bounds(names, limits.velocity),
            "effort": _bounds(names, limits.effort),
        },
    }


def solve_csv_header(joint_names: Any, orientation: bool = False) -> list[str]:
    """``t,x,y,z`` (with ``orientation``: ``rx,ry,rz``, the tool's rotation vector in the world frame [rad]) then
    ``q_<joint>``, ``qd_<joint>``, ``qdd_<joint>``, ``tau_<joint>`` in model order."""
    head = ["t", "x", "y", "z", *(("rx", "ry", "rz") if orientation else ())]
    return head + [f"{kind}_{n}" for kind in ("q", "qd", "qdd", "tau") for n in joint_names]


def solve_csv_chunks(solution: Any, rows: int = 4096) -> Iterator[str]:
    """The solve CSV of one arm (:func:`solve_csv_header`) in pieces of ``rows`` rows, header first: time, FK tool
    position (and, for a task with orientation, rotation vector) in the world frame, q (per joint), q̇, q̈, τ."""
    m = solution.motion
    oriented = getattr(solution, "orientation_mode", "free") != "free"
    rotation = [*solution.tool_rotation_world.T] if oriented else []
    columns = [m.t, *solution.tool_world.T, *rotation, *solution.joint_positions.T, *m.qd.T, *m.qdd.T, *solution.tau.T]
    return table_chunks(solve_csv_header(solution.arm.joint_names, oriented), columns, rows=rows)


def write_solve_csv(handle: IO[str], solution: Any) -> None:
    """One row per sample: time, FK tool position in the world frame, q, q̇, q̈, τ."""
    handle.writelines(solve_csv_chunks(solution))


CHECK_COLUMNS = ("arm", "check", "largest error", "tolerance", "unit", "result")
PEAK_COLUMNS = (
    "arm",
    "joint",
    "q range",
    "q limits",
    "|qd| peak",
    "limit",
    "|qdd| peak",
    "|tau| peak",
    "limit",
    "units",
)


def check_rows(solutions: Any) -> list[tuple[str, ...]]:
    """One row of :data:`CHECK_COLUMNS` per check of each solution, numbers formatted."""
    return [
        (s.arm.name, c.name, f"{c.max_error:.3e}", f"{c.tolerance:.1e}", c.unit, "pass" if c.passed else "FAIL")
        for s in solutions
        for c in s.checks
    ]


def peak_rows(solutions: Any) -> list[tuple[str, ...]]:
    """One row of :data:`PEAK_COLUMNS` per joint of each solution: ranges and peaks against the URDF limits."""
    rows: list[tuple[str, ...]] = []
    for s in solutions:
        m, limits, q = s.motion, s.arm.limits, s.joint_positions
        for j, name in enumerate(s.arm.joint_names):
            units = "rad, rad/s, rad/s², N·m" if s.arm.spec.revolute[j] else "m, m/s, m/s², N"
            rows.append(
                (
                    s.arm.name,
                    name,
                    f"{q[:, j].min():.4g} … {q[:, j].max():.4g}",
                    f"{limits.lower[j]:.3g} … {limits.upper[j]:.3g}",
                    f"{np.abs(m.qd[:, j]).max():.4g}",
                    f"{limits.velocity[j]:.3g}",
                    f"{np.abs(m.qdd[:, j]).max():.4g}",
                    f"{np.abs(s.tau[:, j]).max():.4g}",
                    f"{limits.effort[j]:.4g}",
                    units,
                )
            )
    return rows


def text_table(columns: tuple[str, ...], rows: list[tuple[str, ...]]) -> str:
    """Rows as a plain-text table with aligned columns."""
    widths = [max(len(str(r[k])) for r in [columns, *rows]) for k in range(len(columns))]
    return "\n".join(
        "  ".join(str(cell).ljust(w) for cell, w in zip(row, widths, strict=True)).rstrip() for row in [columns, *rows]
    )


def html_table(columns: tuple[str, ...], rows: list[tuple[str, ...]]) -> str:
    """Rows as an HTML table (cells escaped)."""
    import html

    head = "".join(f"<th>{html.escape(c)}</th>" for c in columns)
    body = "".join("<tr>" + "".join(f"<td>{html.escape(str(c))}</td>" for c in row) + "</tr>" for row in rows)
    return f"<table><tr>{head}</tr>{body}</table>"
