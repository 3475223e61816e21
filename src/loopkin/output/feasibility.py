"""Tables and CSV of ``loopkin fit``, ``place`` and ``compare`` (no matplotlib: the text commands start fast); their
figures and the demo's section: :mod:`loopkin.output.feasibility_figures`."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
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


def fit_rows(fits: Sequence[Any], units: Mapping[tuple[str, str], str] | None = None) -> list[tuple[str, ...]]:
    """One row of :data:`FIT_COLUMNS` per :class:`loopkin.feasibility.Fit`. A jerk impulse (no speed feasible: the
    acceleration jumps on a jerk-limited joint) reads as what it is, an unbounded jerk at every speed against the
    limit in its own units (``units[(arm, joint)]``, e.g. ``rad/s³``, where given), not as the jump in q″ [1/m²]."""
    rows: list[tuple[str, ...]] = []
    for f in fits:
        b = f.binding
        v = _num(f.v_max, 7) if f.feasible else "infeasible"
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
                    _num(abs(b.limit)) + (f" {unit}" if unit else ""),
                )
            )
            continue
        t = _num(b.t) if math.isfinite(b.t) else "any speed"
        rows.append((f.arm, v, _num(f.cycle_time), b.joint, b.quantity, t, _num(b.value), _num(b.limit)))
    return rows


def utilisation_rows(fits: Sequence[Any]) -> list[tuple[str, ...]]:
    """Peak / limit of every joint and quantity at each fit's speed (``-`` where the limit is infinite)."""
    return [
        (f.arm, joint, *(_num(u.get(q), 4) for q in UTILISATION_COLUMNS[2:]))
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
        _num(p.score, 7),
        _num(f.v_max, 7) if feasible else "-",
        _num(f.cycle_time) if feasible else "-",
        binding,
        _num(p.min_manipulability, 4),
        _num(f.max_condition, 4) if f is not None else "-",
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
        starts = ", ".join(_num(p.score, 7) for p in r.starts)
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


COMPARE_COLUMNS = (
    "arm",
    "strategy",
    "speed",
    "v [m/s]",
    "limits",
    "cycle [s]",
    "through M",
    "|x-M| min [m]",
    "deviation [m]",
    "|a| peak",
    "|a| jumps",
    "|jerk| peak",
    "joint qdd peak",
    "joint jerk peak",
    "joint tau peak",
    "energy [J]",
)
CSV_COLUMNS = (
    "arm",
    "strategy",
    "speed",
    "v",
    "feasible",
    "violation",
    "cycle_time",
    "passes_corner",
    "corner_distance",
    "max_deviation",
    "tool_acceleration",
    "acceleration_jumps",
    "jumps",
    "tool_jerk",
    "energy",
)


def _joints(values: Any) -> str:
    return " ".join(f"{v:.4g}" for v in values.values())


def compare_rows(comparison: Any) -> list[tuple[str, ...]]:
    """One row of :data:`COMPARE_COLUMNS` per strategy, arm and speed."""
    rows: list[tuple[str, ...]] = []
    for r in comparison.rows:
        jumps = f"{r.acceleration_jumps:.4g} ×{r.jumps} (impulse in jerk)" if r.jumps else "none"
        rows.append(
            (
                r.arm,
                r.strategy,
                r.speed,
                _num(r.v, 6),
                "ok" if r.feasible else f"exceeds: {r.violation}",
                _num(r.cycle_time, 5),
                "yes" if r.passes_corner else "no",
                f"{r.corner_distance:.2e}",
                _num(r.max_deviation, 4),
                _num(r.tool_acceleration, 4),
                jumps,
                _num(r.tool_jerk, 4),
                _joints(r.joint_acceleration),
                _joints(r.joint_jerk),
                _joints(r.torque),
                _num(r.energy, 4),
            )
        )
    return rows


#: ``loopkin compare``'s text, two tables that fit 100 columns (the joint peaks, one row per joint, with
#: ``--verbose``; every column is in ``--json`` and ``--csv``).
COMPARE_TOOL_COLUMNS = ("arm", "strategy", "speed", "v [m/s]", "cycle [s]", "through M", "|x-M| [m]", "deviation [m]")
COMPARE_PEAK_COLUMNS = ("arm", "strategy", "speed", "|a| peak", "|a| jumps", "|jerk| peak", "energy [J]", "limits")
COMPARE_JOINT_COLUMNS = ("arm", "strategy", "speed", "joint", "qdd peak", "jerk peak", "tau peak")


def compare_tool_rows(comparison: Any) -> list[tuple[str, ...]]:
    """One row of :data:`COMPARE_TOOL_COLUMNS` per strategy, arm and speed (the cells of :func:`compare_rows`)."""
    return [
        (
            r.arm,
            r.strategy,
            r.speed,
            _num(r.v, 6),
            _num(r.cycle_time, 5),
            "yes" if r.passes_corner else "no",
            f"{r.corner_distance:.2e}",
            _num(r.max_deviation, 4),
        )
        for r in comparison.rows
    ]


def compare_peak_rows(comparison: Any) -> list[tuple[str, ...]]:
    """One row of :data:`COMPARE_PEAK_COLUMNS` per strategy, arm and speed; ``limits`` "ok" or "exceeds" (which
    limit: :func:`compare_text`); the jumps of |a| as "size ×count" (each an impulse in jerk)."""
    return [
        (
            r.arm,
            r.strategy,
            r.speed,
            _num(r.tool_acceleration, 4),
            f"{r.acceleration_jumps:.4g} ×{r.jumps}" if r.jumps else "none",
            _num(r.tool_jerk, 4),
            _num(r.energy, 4),
            "ok" if r.feasible else "exceeds",
        )
        for r in comparison.rows
    ]


def compare_joint_rows(comparison: Any) -> list[tuple[str, ...]]:
    """One row of :data:`COMPARE_JOINT_COLUMNS` per strategy, arm, speed and joint."""
    return [
        (
            r.arm,
            r.strategy,
            r.speed,
            joint,
            _num(r.joint_acceleration[joint], 4),
            _num(r.joint_jerk[joint], 4),
            _num(r.torque[joint], 4),
        )
        for r in comparison.rows
        for joint in r.joint_acceleration
    ]


#: The last note under the demo's compare table (joint columns there, one per kind, joints in model order).
COMPARE_TABLE_NOTE = (
    "joint columns list the joints in model order; peaks of jerk are between the acceleration jumps "
    "(at a jump the jerk is an impulse, counted under |a| jumps)"
)
#: The last note under ``loopkin compare``'s text tables.
COMPARE_TEXT_NOTE = (
    "speed: fastest = each strategy at its own fastest feasible speed, common = all at --vmax; |a| "
    "jumps: size ×number of the jumps in tool acceleration (at a jump the jerk is an impulse in jerk; "
    "|jerk| peak is between the jumps); the joint peaks: --verbose, --json or --csv"
)


def strategy_notes(comparison: Any) -> list[str]:
    """The paragraphs on the strategies under a compare table (text and page alike): each strategy with no feasible
    speed on an arm and why, each strategy not compared and why."""
    parts: list[str] = []
    for (strategy, arm), f in comparison.fits.items():
        if not f.feasible:
            extra = (
                f"; ignoring the impulses v_max would be {f.v_max_ignoring_impulses:.6g} m/s"
                if f.v_max_ignoring_impulses is not None
                else ""
            )
            parts.append(
                f"{arm} / {strategy}: no feasible speed: {f.binding.joint} {f.binding.quantity}: "
                f"{f.binding.reason}{extra}"
            )
    for strategy, why in comparison.missing.items():
        parts.append(f"{strategy}: not compared ({why})")
    return parts


def compare_notes(comparison: Any) -> list[str]:
    """The paragraphs under the comparison's table on the demo page (its joint columns one per kind):
    :func:`strategy_notes`, then how to read the joint columns (:data:`COMPARE_TABLE_NOTE`)."""
    return [*strategy_notes(comparison), COMPARE_TABLE_NOTE]


#: ``loopkin compare --speed-law fastest``'s third table: each strategy on each arm under both speed laws.
LAW_COLUMNS = ("arm", "strategy", "paper [s]", "fastest [s]", "ratio", "fastest law binds")
#: How :func:`law_binds` writes a limit's quantity (the stretches where it binds: ``--json``).
LAW_QUANTITIES = {"velocity": "qd", "acceleration": "qdd", "effort": "tau", "jerk": "jerk"}
#: The note under the table of :data:`LAW_COLUMNS`.
LAW_TEXT_NOTE = (
    "paper [s]: the paper's law at each strategy's own fastest feasible speed (speed fastest above); "
    "fastest [s]: the time-optimal law of the same path under the same limits (jerk-limited where the "
    "arm's limits have jerk limits; with --corner-speed it also passes every loop corner at that speed, "
    "which can take longer than the paper's law); ratio: fastest / paper; fastest law binds: the "
    "limits it runs at somewhere, by quantity (qd velocity, qdd acceleration, jerk, tau effort) and "
    "joint (within 1e-6 of the limit; under jerk limits within 1 %, the jerk-limited law's margin); "
    "where along the path: --json or --csv"
)


def law_binds(binding: Sequence[Mapping[str, Any]]) -> str:
    """The limits a fastest law binds, grouped by quantity in the order met: ``qd theta3; tau theta1 theta2``."""
    groups: dict[str, list[str]] = {}
    for b in binding:
        quantity = str(b["quantity"])
        joints = groups.setdefault(LAW_QUANTITIES.get(quantity, quantity), [])
        if b["joint"] != "tool":
            joints.append(str(b["joint"]))
    return "; ".join(" ".join([quantity, *joints]) for quantity, joints in groups.items()) or "-"


def law_rows(laws: Sequence[Any]) -> list[tuple[str, ...]]:
    """One row of :data:`LAW_COLUMNS` per :class:`loopkin.api.comparison.LawComparison` (``-`` where the fastest
    law was skipped: :func:`law_notes` says why)."""
    rows: list[tuple[str, ...]] = []
    for law in laws:
        paper = "infeasible" if law.paper_cycle_time is None else _num(law.paper_cycle_time, 5)
        if law.fastest is None:
            rows.append((law.arm, law.strategy, paper, "-", "-", "skipped"))
            continue
        ratio = "-" if law.ratio is None else f"{law.ratio:.3f}"
        rows.append((law.arm, law.strategy, paper, _num(law.cycle_time, 5), ratio, law_binds(law.fastest.binding)))
    return rows


def law_notes(laws: Sequence[Any]) -> list[str]:
    """One paragraph per strategy and arm the fastest law skipped, with why."""
    return [f"{law.arm} / {law.strategy}: fastest law skipped: {law.skipped}" for law in laws if law.fastest is None]


def compare_text(comparison: Any, verbose: bool = False, laws: Sequence[Any] | None = None) -> str:
    """The plain-text report of ``loopkin compare``: the tool table, the peaks table (and with ``verbose`` the
    joint peaks, one row per joint), with ``laws`` (``--speed-law fastest``) the table of both speed laws
    (:func:`law_rows`), the limits exceeded, :func:`strategy_notes`, :func:`law_notes` and :data:`LAW_TEXT_NOTE`
    and :data:`COMPARE_TEXT_NOTE`, each line within 100 columns where the names allow."""
    import textwrap

    parts = [
        text_table(COMPARE_TOOL_COLUMNS, compare_tool_rows(comparison)),
        text_table(COMPARE_PEAK_COLUMNS, compare_peak_rows(comparison)),
    ]
    if verbose:
        parts.append(text_table(COMPARE_JOINT_COLUMNS, compare_joint_rows(comparison)))
    if laws is not None:
        parts.append(text_table(LAW_COLUMNS, law_rows(laws)))
    exceeded = [
        f"{r.arm} / {r.strategy} at the {r.speed} speed exceeds: {r.violation}"
        for r in comparison.rows
        if not r.feasible
    ]
    notes = [*exceeded, *strategy_notes(comparison)]
    if laws is not None:
        notes += [*law_notes(laws), LAW_TEXT_NOTE]
    parts += [
        textwrap.fill(note, 100, subsequent_indent="  ", break_on_hyphens=False) for note in [*notes, COMPARE_TEXT_NOTE]
    ]
    return "\n\n".join(parts)


#: The columns ``loopkin compare --speed-law fastest --csv`` adds to every row: the fastest law of the row's
#: strategy on its arm (its cycle time [s], the limits it binds as ``joint quantity`` joined by ``;``, why it was
#: skipped; empty where it does not apply).
LAW_CSV_COLUMNS = ("fastest_law_cycle_time", "fastest_law_binding", "fastest_law_skipped")


def _law_cells(law: Any) -> list[str]:
    if law is None:  # the arm could not follow the strategy: no fit, no law
        return ["", "", ""]
    if law.fastest is None:
        return ["", "", str(law.skipped).replace(",", ";")]
    binding = ";".join(f"{b['joint']} {b['quantity']}" for b in law.fastest.binding)
    return [f"{law.cycle_time:.15g}", binding, ""]


def write_compare_csv(handle: Any, comparison: Any, laws: Sequence[Any] | None = None) -> None:
    """One row per strategy, arm and speed with :data:`CSV_COLUMNS`, then per-joint peaks as ``<kind>_<joint>``;
    with ``laws`` (``--speed-law fastest``), :data:`LAW_CSV_COLUMNS` last."""
    rows = comparison.rows
    joint_names = list(dict.fromkeys(n for r in rows for n in r.torque))
    kinds = ("joint_acceleration", "joint_jerk", "joint_acceleration_jumps", "torque")
    header = [*CSV_COLUMNS, *(f"{k}_{n}" for k in kinds for n in joint_names)]
    if laws is not None:
        header += LAW_CSV_COLUMNS
    by_row = {(law.arm, law.strategy): law for law in laws or ()}
    handle.write(",".join(header) + "\n")
    for r in rows:
        cells = [
            str(getattr(r, c)) if isinstance(getattr(r, c), str | bool | int) else f"{getattr(r, c):.15g}"
            for c in CSV_COLUMNS
        ]
        cells += [f"{getattr(r, k)[n]:.15g}" if n in getattr(r, k) else "" for k in kinds for n in joint_names]
        if laws is not None:
            cells += _law_cells(by_row.get((r.arm, r.strategy)))
        handle.write(",".join(cells) + "\n")


LAW_PAGE_COLUMNS = (
    "arm",
    "paper's law v [m/s]",
    "paper's law cycle [s]",
    "paper's law binds",
    "fastest law cycle [s]",
    "ratio",
    "fastest law binds",
)


def law_profile_rows(laws: Sequence[Any]) -> list[tuple[str, ...]]:
    """One row of :data:`LAW_PAGE_COLUMNS` per :class:`loopkin.feasibility.LawProfile`."""
    rows: list[tuple[str, ...]] = []
    for law in laws:
        feasible = law.paper_cycle_time is not None
        rows.append(
            (
                law.arm,
                _num(law.paper_v, 5) if feasible else "infeasible",
                _num(law.paper_cycle_time, 5) if feasible else "-",
                law.paper_binding,
                _num(law.cycle_time, 5),
                "-" if law.ratio is None else f"{law.ratio:.3f}",
                law_binds(law.binding),
            )
        )
    return rows
