"""Tables and CSV of ``loopkin compare`` (which corner strategy): the text report (:func:`compare_text`: the tool
table, the peaks table, with ``--verbose`` the joint peaks, and the notes), the wide table of the demo page
(:data:`COMPARE_COLUMNS`, :func:`compare_rows`, :func:`compare_notes`) and the CSV (:func:`write_compare_csv`). The
speed laws' table and columns they add with ``--speed-law fastest``: :mod:`loopkin.output.speed_law_tables`."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from loopkin.output.feasibility import number_cell
from loopkin.output.records import text_table
from loopkin.output.speed_law_tables import LAW_COLUMNS, LAW_CSV_COLUMNS, LAW_TEXT_NOTE, law_cells, law_notes, law_rows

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
                number_cell(r.v, 6),
                "ok" if r.feasible else f"exceeds: {r.violation}",
                number_cell(r.cycle_time, 5),
                "yes" if r.passes_corner else "no",
                f"{r.corner_distance:.2e}",
                number_cell(r.max_deviation, 4),
                number_cell(r.tool_acceleration, 4),
                jumps,
                number_cell(r.tool_jerk, 4),
                _joints(r.joint_acceleration),
                _joints(r.joint_jerk),
                _joints(r.torque),
                number_cell(r.energy, 4),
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
            number_cell(r.v, 6),
            number_cell(r.cycle_time, 5),
            "yes" if r.passes_corner else "no",
            f"{r.corner_distance:.2e}",
            number_cell(r.max_deviation, 4),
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
            number_cell(r.tool_acceleration, 4),
            f"{r.acceleration_jumps:.4g} ×{r.jumps}" if r.jumps else "none",
            number_cell(r.tool_jerk, 4),
            number_cell(r.energy, 4),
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
            number_cell(r.joint_acceleration[joint], 4),
            number_cell(r.joint_jerk[joint], 4),
            number_cell(r.torque[joint], 4),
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
            cells += law_cells(by_row.get((r.arm, r.strategy)))
        handle.write(",".join(cells) + "\n")
