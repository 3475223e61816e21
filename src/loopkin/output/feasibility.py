"""Tables, CSV and figures of ``loopkin fit``, ``place`` and ``compare`` (matplotlib imported by the figure
functions only, so the text commands start fast)."""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

from loopkin.output.records import text_table

FIT_COLUMNS = ("arm", "v_max [m/s]", "cycle [s]", "binding joint", "quantity", "t [s]", "value", "limit")
UTILISATION_COLUMNS = ("arm", "joint", "position", "velocity", "acceleration", "jerk", "effort")


def _num(x: float | None, digits: int = 6) -> str:
    if x is None:
        return "-"
    if math.isinf(x):
        return "impulse" if x > 0 else "-inf"
    return f"{x:.{digits}g}"


def fit_rows(fits: Sequence[Any]) -> list[tuple[str, ...]]:
    """One row of :data:`FIT_COLUMNS` per :class:`loopkin.feasibility.Fit`."""
    rows: list[tuple[str, ...]] = []
    for f in fits:
        b = f.binding
        v = _num(f.v_max, 7) if f.feasible else "infeasible"
        t = _num(b.t) if math.isfinite(b.t) else "any speed"
        rows.append((f.arm, v, _num(f.cycle_time), b.joint, b.quantity + (" impulse" if b.impulse else ""), t,
                     _num(b.value), _num(b.limit)))  # fmt: skip
    return rows


def utilisation_rows(fits: Sequence[Any]) -> list[tuple[str, ...]]:
    """Peak / limit of every joint and quantity at each fit's speed (``-`` where the limit is infinite)."""
    return [
        (f.arm, joint, *(_num(u.get(q), 4) for q in UTILISATION_COLUMNS[2:]))
        for f in fits
        for joint, u in f.utilisation.items()
    ]


def fit_text(fits: Sequence[Any]) -> str:
    """The plain-text report of ``loopkin fit``: speeds and bindings, utilisation, notes."""
    parts = [text_table(FIT_COLUMNS, fit_rows(fits))]
    if any(f.feasible for f in fits):
        parts.append("utilisation (peak / limit) at v_max:\n" + text_table(UTILISATION_COLUMNS, utilisation_rows(
            [f for f in fits if f.feasible])))  # fmt: skip
    for f in fits:
        lines = [f"{f.arm}: " + (f.binding.reason if not f.feasible else
                                 f"v_max accurate to {f.accuracy:.0e} relative; the {f.samples} samples alone gave "
                                 f"{f.sampled_v_max:.9g} m/s (+{f.sampled_v_max / f.v_max - 1:.2e})")]  # fmt: skip
        if f.v_max_ignoring_impulses is not None:
            lines.append(f"  ignoring the jerk impulses (jerk limit between the jumps only) v_max would be "
                         f"{f.v_max_ignoring_impulses:.7g} m/s")  # fmt: skip
        lines += [f"  note: {n}" for n in f.notes]
        parts.append("\n".join(lines))
    return "\n\n".join(parts)


PLACE_COLUMNS = ("arm", "rank", "--base X,Y,Z,YAW", "score", "v_max [m/s]", "cycle [s]", "binding", "min manip.",
                 "max cond.", "note")  # fmt: skip


def _placement_row(arm: str, rank: str, p: Any) -> tuple[str, ...]:
    f = p.fit
    feasible = f is not None and f.feasible
    binding = f"{f.binding.joint} {f.binding.quantity}" if f is not None else "-"
    note = p.reason[:60] if p.reason else ("at the box edge: " + ",".join(p.at_edge) if p.at_edge else "")
    return (arm, rank, p.option, _num(p.score, 7), _num(f.v_max, 7) if feasible else "-",
            _num(f.cycle_time) if feasible else "-", binding, _num(p.min_manipulability, 4),
            _num(f.max_condition, 4) if f is not None else "-", note)  # fmt: skip


def place_text(results: Sequence[Any]) -> str:
    """The plain-text report of ``loopkin place``: best placements, the default base, the evidence."""
    rows: list[tuple[str, ...]] = []
    for r in results:
        rows += [_placement_row(r.arm, str(k + 1), p) for k, p in enumerate(r.best)]
        rows.append(_placement_row(r.arm, "default", r.default))
    parts = [text_table(PLACE_COLUMNS, rows)]
    for r in results:
        starts = ", ".join(_num(p.score, 7) for p in r.starts)
        verdict = (f"improves on the default base by {r.best[0].score / r.default.score - 1:+.3%}"
                   if r.improved and r.default.score > 0 else
                   "improves on the default base, which scores 0" if r.improved else
                   "the default base is already the best found")  # fmt: skip
        parts.append(f"{r.arm} ({r.objective}): {verdict}; {r.evaluations} evaluations; local searches from "
                     f"{len(r.starts)} starts ended at {starts} ({r.agreeing} agree to 1e-3)\n"
                     f"  chosen: --base {r.best[0].option}")  # fmt: skip
    return "\n\n".join(parts)
