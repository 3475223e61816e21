"""The tables of the speed laws side by side: ``loopkin compare --speed-law fastest``'s third table
(:data:`LAW_COLUMNS`, :func:`law_rows`, :func:`law_notes`, :data:`LAW_TEXT_NOTE`) and its CSV columns
(:data:`LAW_CSV_COLUMNS`, :func:`law_cells`), the demo page's table of both laws per arm (:data:`LAW_PAGE_COLUMNS`,
:func:`law_profile_rows`), and how each writes the limits a fastest law binds (:func:`law_binds`)."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

from loopkin.output.feasibility import number_cell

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
        paper = "infeasible" if law.paper_cycle_time is None else number_cell(law.paper_cycle_time, 5)
        if law.fastest is None:
            rows.append((law.arm, law.strategy, paper, "-", "-", "skipped"))
            continue
        ratio = "-" if law.ratio is None else f"{law.ratio:.3f}"
        rows.append(
            (law.arm, law.strategy, paper, number_cell(law.cycle_time, 5), ratio, law_binds(law.fastest.binding))
        )
    return rows


def law_notes(laws: Sequence[Any]) -> list[str]:
    """One paragraph per strategy and arm the fastest law skipped, with why."""
    return [f"{law.arm} / {law.strategy}: fastest law skipped: {law.skipped}" for law in laws if law.fastest is None]


#: The columns ``loopkin compare --speed-law fastest --csv`` adds to every row: the fastest law of the row's
#: strategy on its arm (its cycle time [s], the limits it binds as ``joint quantity`` joined by ``;``, why it was
#: skipped; empty where it does not apply).
LAW_CSV_COLUMNS = ("fastest_law_cycle_time", "fastest_law_binding", "fastest_law_skipped")


def law_cells(law: Any) -> list[str]:
    """The cells of :data:`LAW_CSV_COLUMNS` for one row's :class:`loopkin.api.comparison.LawComparison` (None: the
    arm could not follow the strategy)."""
    if law is None:  # the arm could not follow the strategy: no fit, no law
        return ["", "", ""]
    if law.fastest is None:
        return ["", "", str(law.skipped).replace(",", ";")]
    binding = ";".join(f"{b['joint']} {b['quantity']}" for b in law.fastest.binding)
    return [f"{law.cycle_time:.15g}", binding, ""]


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
                number_cell(law.paper_v, 5) if feasible else "infeasible",
                number_cell(law.paper_cycle_time, 5) if feasible else "-",
                law.paper_binding,
                number_cell(law.cycle_time, 5),
                "-" if law.ratio is None else f"{law.ratio:.3f}",
                law_binds(law.binding),
            )
        )
    return rows
