"""Tables of ``loopkin fit`` and ``loopkin place`` (no matplotlib: the text commands start fast), and
:func:`number_cell`, the way every feasibility table writes a number. ``loopkin compare``'s tables and CSV:
:mod:`loopkin.output.compare_tables`; the speed laws' tables: :mod:`loopkin.output.speed_law_tables`; the figures
and the demo's section: :mod:`loopkin.output.feasibility_figures`."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

from loopkin.output.records import text_table

FIT_COLUMNS = ("arm", "v_max [m/s]", "cycle [s]", "binding joint", "quantity", "t [s]", "value", "limit")


UTILISATION_COLUMNS = ("arm", "joint", "position", "velocity", "acceleration", "jerk", "effort")


def number_cell(x: float | None, digits: int = 6) -> str:
    """``x`` to ``digits`` significant digits; ``-`` for None (no limit, no value), ``impulse`` for +inf (a jerk
    impulse's utilisation), ``-inf`` for -inf."""
    if x is None:
        return "-"
    if math.isinf(x):
        return "impulse" if x > 0 else "-inf"
    return f"{x:.{digits}g}"


def fit_rows(fits: Sequence[Any], units: Mapping[tuple[str, str], str] | None = None) -> list[tuple[str, ...]]:
    """One row of :data:`FIT_COLUMNS` per :class:`loopkin.feasibility.Fit`. A jerk impulse (no speed feasible: the
    acceleration jumps on a jerk-limited joint) reads as what it is, an unbounded jerk at every speed against the
    limit in its own units (``units[(arm, joint)]``, e.g. ``rad/s³``, where given), not as the jump in q″ [1/m²]."""
    rows: list[tuple[str, ...]] = []
    for f in fits:
        b = f.binding
        v = number_cell(f.v_max, 7) if f.feasible else "infeasible"
        if b.impulse:
            unit = (units or {}).get((f.arm, b.joint))
            rows.append(
                (
                    f.arm,
                    v,
                    "-",
                    b.joint,
                    "jerk",
                    "every speed",
                    "unbounded at jumps",
                    number_cell(abs(b.limit)) + (f" {unit}" if unit else ""),
                )
            )
            continue
        t = number_cell(b.t) if math.isfinite(b.t) else "any speed"
        rows.append(
            (f.arm, v, number_cell(f.cycle_time), b.joint, b.quantity, t, number_cell(b.value), number_cell(b.limit))
        )
    return rows


def utilisation_rows(fits: Sequence[Any]) -> list[tuple[str, ...]]:
    """Peak / limit of every joint and quantity at each fit's speed (``-`` where the limit is infinite)."""
    return [
        (f.arm, joint, *(number_cell(u.get(q), 4) for q in UTILISATION_COLUMNS[2:]))
        for f in fits
        for joint, u in f.utilisation.items()
    ]


def fit_text(
    fits: Sequence[Any], units: Mapping[tuple[str, str], str] | None = None, advice: Mapping[str, str] | None = None
) -> str:
    """The plain-text report of ``loopkin fit``: speeds and bindings (jerk limits in ``units``, see
    :func:`fit_rows`), utilisation, notes, and per arm ``advice[arm]`` (what to change) where given."""
    parts = [text_table(FIT_COLUMNS, fit_rows(fits, units))]
    if any(f.feasible for f in fits):
        parts.append(
            "utilisation (peak / limit) at v_max:\n"
            + text_table(UTILISATION_COLUMNS, utilisation_rows([f for f in fits if f.feasible]))
        )
    for f in fits:
        lines = [
            f"{f.arm}: "
            + (
                f.binding.reason
                if not f.feasible
                else f"v_max accurate to {f.accuracy:.0e} relative; the {f.samples} samples alone gave "
                f"{f.sampled_v_max:.9g} m/s (+{f.sampled_v_max / f.v_max - 1:.2e})"
            )
        ]
        lines.append(f"  tool task: orientation {f.orientation}, {f.ik} IK")
        if f.v_max_ignoring_impulses is not None:
            lines.append(
                f"  ignoring the jerk impulses (jerk limit between the jumps only) v_max would be "
                f"{f.v_max_ignoring_impulses:.7g} m/s"
            )
        lines += [f"  note: {n}" for n in f.notes]
        if advice is not None and f.arm in advice:
            lines.append(f"  {advice[f.arm]}")
        parts.append("\n".join(lines))
    return "\n\n".join(parts)


PLACE_COLUMNS = (
    "arm",
    "rank",
    "--base X,Y,Z,YAW",
    "score",
    "v_max [m/s]",
    "cycle [s]",
    "binding",
    "min manip.",
    "max cond.",
    "note",
)


def _placement_row(arm: str, rank: str, p: Any) -> tuple[str, ...]:
    f = p.fit
    feasible = f is not None and f.feasible
    binding = f"{f.binding.joint} {f.binding.quantity}" if f is not None else "-"
    note = p.reason[:60] if p.reason else ("at the box edge: " + ",".join(p.at_edge) if p.at_edge else "")
    return (
        arm,
        rank,
        p.option,
        number_cell(p.score, 7),
        number_cell(f.v_max, 7) if feasible else "-",
        number_cell(f.cycle_time) if feasible else "-",
        binding,
        number_cell(p.min_manipulability, 4),
        number_cell(f.max_condition, 4) if f is not None else "-",
        note,
    )


def place_text(results: Sequence[Any]) -> str:
    """The plain-text report of ``loopkin place``: best placements, the default base, the evidence."""
    rows: list[tuple[str, ...]] = []
    for r in results:
        rows += [_placement_row(r.arm, str(k + 1), p) for k, p in enumerate(r.best)]
        rows.append(_placement_row(r.arm, "default", r.default))
    parts = [text_table(PLACE_COLUMNS, rows)]
    for r in results:
        starts = ", ".join(number_cell(p.score, 7) for p in r.starts)
        verdict = (
            f"improves on the default base by {r.best[0].score / r.default.score - 1:+.3%}"
            if r.improved and r.default.score > 0
            else "improves on the default base, which scores 0"
            if r.improved
            else "the default base is already the best found"
        )
        parts.append(
            f"{r.arm} ({r.objective}): {verdict}; {r.evaluations} evaluations; local searches from "
            f"{len(r.starts)} starts ended at {starts} ({r.agreeing} agree to 1e-3)\n"
            f"  chosen: --base {r.best[0].option}"
        )
    return "\n\n".join(parts)
