"""Tables, CSV and figures of ``loopkin fit``, ``place`` and ``compare`` (matplotlib imported by the figure
functions only, so the text commands start fast)."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from loopkin.output.records import text_table

if TYPE_CHECKING:
    from loopkin.feasibility.report import FeasibilityReport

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
            rows.append((f.arm, v, "-", b.joint, "jerk", "every speed", "unbounded at jumps",
                         _num(abs(b.limit)) + (f" {unit}" if unit else "")))  # fmt: skip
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
        parts.append("utilisation (peak / limit) at v_max:\n" + text_table(UTILISATION_COLUMNS, utilisation_rows(
            [f for f in fits if f.feasible])))  # fmt: skip
    for f in fits:
        lines = [f"{f.arm}: " + (f.binding.reason if not f.feasible else
                                 f"v_max accurate to {f.accuracy:.0e} relative; the {f.samples} samples alone gave "
                                 f"{f.sampled_v_max:.9g} m/s (+{f.sampled_v_max / f.v_max - 1:.2e})")]  # fmt: skip
        lines.append(f"  tool task: orientation {f.orientation}, {f.ik} IK")
        if f.v_max_ignoring_impulses is not None:
            lines.append(f"  ignoring the jerk impulses (jerk limit between the jumps only) v_max would be "
                         f"{f.v_max_ignoring_impulses:.7g} m/s")  # fmt: skip
        lines += [f"  note: {n}" for n in f.notes]
        if advice is not None and f.arm in advice:
            lines.append(f"  {advice[f.arm]}")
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


COMPARE_COLUMNS = ("arm", "strategy", "speed", "v [m/s]", "limits", "cycle [s]", "through M", "|x-M| min [m]",
                   "deviation [m]", "|a| peak", "|a| jumps", "|jerk| peak", "joint qdd peak", "joint jerk peak",
                   "joint tau peak", "energy [J]")  # fmt: skip
CSV_COLUMNS = ("arm", "strategy", "speed", "v", "feasible", "violation", "cycle_time", "passes_corner",
               "corner_distance", "max_deviation", "tool_acceleration", "acceleration_jumps", "jumps", "tool_jerk",
               "energy")  # fmt: skip


def _joints(values: Any) -> str:
    return " ".join(f"{v:.4g}" for v in values.values())


def compare_rows(comparison: Any) -> list[tuple[str, ...]]:
    """One row of :data:`COMPARE_COLUMNS` per strategy, arm and speed."""
    rows: list[tuple[str, ...]] = []
    for r in comparison.rows:
        jumps = f"{r.acceleration_jumps:.4g} ×{r.jumps} (impulse in jerk)" if r.jumps else "none"
        rows.append((r.arm, r.strategy, r.speed, _num(r.v, 6), "ok" if r.feasible else f"exceeds: {r.violation}",
                     _num(r.cycle_time, 5), "yes" if r.passes_corner else "no", f"{r.corner_distance:.2e}",
                     _num(r.max_deviation, 4), _num(r.tool_acceleration, 4), jumps, _num(r.tool_jerk, 4),
                     _joints(r.joint_acceleration), _joints(r.joint_jerk), _joints(r.torque),
                     _num(r.energy, 4)))  # fmt: skip
    return rows


#: ``loopkin compare``'s text, two tables that fit 100 columns (the joint peaks, one row per joint, with
#: ``--verbose``; every column is in ``--json`` and ``--csv``).
COMPARE_TOOL_COLUMNS = ("arm", "strategy", "speed", "v [m/s]", "cycle [s]", "through M", "|x-M| [m]",
                        "deviation [m]")  # fmt: skip
COMPARE_PEAK_COLUMNS = ("arm", "strategy", "speed", "|a| peak", "|a| jumps", "|jerk| peak", "energy [J]", "limits")
COMPARE_JOINT_COLUMNS = ("arm", "strategy", "speed", "joint", "qdd peak", "jerk peak", "tau peak")


def compare_tool_rows(comparison: Any) -> list[tuple[str, ...]]:
    """One row of :data:`COMPARE_TOOL_COLUMNS` per strategy, arm and speed (the cells of :func:`compare_rows`)."""
    return [(r.arm, r.strategy, r.speed, _num(r.v, 6), _num(r.cycle_time, 5), "yes" if r.passes_corner else "no",
             f"{r.corner_distance:.2e}", _num(r.max_deviation, 4)) for r in comparison.rows]  # fmt: skip


def compare_peak_rows(comparison: Any) -> list[tuple[str, ...]]:
    """One row of :data:`COMPARE_PEAK_COLUMNS` per strategy, arm and speed; ``limits`` "ok" or "exceeds" (which
    limit: :func:`compare_text`); the jumps of |a| as "size ×count" (each an impulse in jerk)."""
    return [(r.arm, r.strategy, r.speed, _num(r.tool_acceleration, 4),
             f"{r.acceleration_jumps:.4g} ×{r.jumps}" if r.jumps else "none", _num(r.tool_jerk, 4),
             _num(r.energy, 4), "ok" if r.feasible else "exceeds") for r in comparison.rows]  # fmt: skip


def compare_joint_rows(comparison: Any) -> list[tuple[str, ...]]:
    """One row of :data:`COMPARE_JOINT_COLUMNS` per strategy, arm, speed and joint."""
    return [(r.arm, r.strategy, r.speed, joint, _num(r.joint_acceleration[joint], 4), _num(r.joint_jerk[joint], 4),
             _num(r.torque[joint], 4)) for r in comparison.rows for joint in r.joint_acceleration]  # fmt: skip


#: The last note under the demo's compare table (joint columns there, one per kind, joints in model order).
COMPARE_TABLE_NOTE = ("joint columns list the joints in model order; peaks of jerk are between the acceleration jumps "
                      "(at a jump the jerk is an impulse, counted under |a| jumps)")  # fmt: skip
#: The last note under ``loopkin compare``'s text tables.
COMPARE_TEXT_NOTE = ("speed: fastest = each strategy at its own fastest feasible speed, common = all at --vmax; |a| "
                     "jumps: size ×number of the jumps in tool acceleration (at a jump the jerk is an impulse in jerk; "
                     "|jerk| peak is between the jumps); the joint peaks: --verbose, --json or --csv")  # fmt: skip


def strategy_notes(comparison: Any) -> list[str]:
    """The paragraphs on the strategies under a compare table (text and page alike): each strategy with no feasible
    speed on an arm and why, each strategy not compared and why."""
    parts: list[str] = []
    for (strategy, arm), f in comparison.fits.items():
        if not f.feasible:
            extra = (f"; ignoring the impulses v_max would be {f.v_max_ignoring_impulses:.6g} m/s"
                     if f.v_max_ignoring_impulses is not None else "")  # fmt: skip
            parts.append(f"{arm} / {strategy}: no feasible speed: {f.binding.joint} {f.binding.quantity}: "
                         f"{f.binding.reason}{extra}")  # fmt: skip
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
LAW_TEXT_NOTE = ("paper [s]: the paper's law at each strategy's own fastest feasible speed (speed fastest above); "
                 "fastest [s]: the time-optimal law of the same path under the same limits (jerk-limited where the "
                 "arm's limits have jerk limits; with --corner-speed it also passes every loop corner at that speed, "
                 "which can take longer than the paper's law); ratio: fastest / paper; fastest law binds: the "
                 "limits it runs at somewhere, by quantity (qd velocity, qdd acceleration, jerk, tau effort) and "
                 "joint (within 1e-6 of the limit; under jerk limits within 1 %, the jerk-limited law's margin); "
                 "where along the path: --json or --csv")  # fmt: skip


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
    """One row of :data:`LAW_COLUMNS` per :class:`loopkin.api.feasibility.LawComparison` (``-`` where the fastest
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

    parts = [text_table(COMPARE_TOOL_COLUMNS, compare_tool_rows(comparison)),
             text_table(COMPARE_PEAK_COLUMNS, compare_peak_rows(comparison))]  # fmt: skip
    if verbose:
        parts.append(text_table(COMPARE_JOINT_COLUMNS, compare_joint_rows(comparison)))
    if laws is not None:
        parts.append(text_table(LAW_COLUMNS, law_rows(laws)))
    exceeded = [f"{r.arm} / {r.strategy} at the {r.speed} speed exceeds: {r.violation}"
                for r in comparison.rows if not r.feasible]  # fmt: skip
    notes = [*exceeded, *strategy_notes(comparison)]
    if laws is not None:
        notes += [*law_notes(laws), LAW_TEXT_NOTE]
    parts += [textwrap.fill(note, 100, subsequent_indent="  ", break_on_hyphens=False)
              for note in [*notes, COMPARE_TEXT_NOTE]]  # fmt: skip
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
        cells = [str(getattr(r, c)) if isinstance(getattr(r, c), str | bool | int) else f"{getattr(r, c):.15g}"
                 for c in CSV_COLUMNS]  # fmt: skip
        cells += [f"{getattr(r, k)[n]:.15g}" if n in getattr(r, k) else "" for k in kinds for n in joint_names]
        if laws is not None:
            cells += _law_cells(by_row.get((r.arm, r.strategy)))
        handle.write(",".join(cells) + "\n")


_MARKERS = {"loop": "o", "clothoid_loop": "s", "clothoid-loop": "s", "blend": "^", "stop": "X"}


def fig_tradeoff(comparison: Any) -> Any:
    """Cycle time against the largest deviation from the sharp corner, each strategy at its fastest feasible speed:
    one marker per strategy (shape) and arm (colour); infeasible strategies are listed in the title."""
    from loopkin.output.plots import new_figure

    fig, ax = new_figure(1, 1, height=4.2)
    a = ax[0, 0]
    arms = list(dict.fromkeys(arm for _, arm in comparison.fits))
    for r in comparison.fastest:
        colour = f"C{arms.index(r.arm)}"
        a.scatter(r.max_deviation * 1e3, r.cycle_time, marker=_MARKERS.get(r.strategy, "D"), s=60, color=colour,
                  edgecolor="k", lw=0.5, label=f"{r.arm} / {r.strategy}")  # fmt: skip
    deviations = [r.max_deviation * 1e3 for r in comparison.fastest]
    if deviations:
        right = 1.2 * max(deviations) + 1e-3
        a.set_xlim(-0.04 * right, right)  # markers at 0 (a stop passes through the corner) stay whole
    a.ticklabel_format(useOffset=False)
    none = [f"{arm}/{s}" for (s, arm), f in comparison.fits.items() if not f.feasible]
    a.set_xlabel("largest deviation from the sharp corner [mm]")
    a.set_ylabel("cycle time at the fastest feasible speed [s]")
    a.set_title("Which corner: cycle time vs corner deviation" + (f"\n(no feasible speed: {', '.join(none)})"
                                                                     if none else ""), fontsize=10)  # fmt: skip
    a.grid(True, lw=0.3)
    legend = a.legend(fontsize=7, loc="best")
    place_labels(fig, a, [(f"{r.v:.3g} m/s", r.max_deviation * 1e3, r.cycle_time) for r in comparison.fastest],
                 avoid=[legend])  # fmt: skip
    return fig


#: Where :func:`place_labels` tries a label, in order: offsets [points] from its point and the alignment there
#: (right and up first, as before), then further up and down.
LABEL_SPOTS = tuple(
    ((dx, dy), ("left" if dx > 0 else "right"), ("bottom" if dy >= 0 else "top"))
    for dy in (3, -3, 11, -11, 19, -19, 27, -27)
    for dx in (4, -4)
)


def place_labels(fig: Any, ax: Any, labels: Sequence[tuple[str, float, float]], *, avoid: Sequence[Any] = (),
                 fontsize: float = 7) -> list[Any]:  # fmt: skip
    """Annotate ``ax`` with each (text, x, y) in data units at the first of :data:`LABEL_SPOTS` where its box
    (as the renderer measures it, after the figure's layout) overlaps no label placed before, none of the artists
    ``avoid`` (e.g. the legend) and stays inside the axes; where no spot is free, the first. Returns the texts."""
    fig.canvas.draw()  # the constrained layout settles the axes before the boxes are measured
    renderer = fig.canvas.get_renderer()
    frame = ax.get_window_extent(renderer)
    taken = [artist.get_window_extent(renderer) for artist in avoid]
    texts = []
    for text, x, y in labels:
        for k, (offset, ha, va) in enumerate(LABEL_SPOTS):
            label = ax.annotate(text, (x, y), xytext=offset, textcoords="offset points", fontsize=fontsize, ha=ha,
                                va=va)  # fmt: skip
            box = label.get_window_extent(renderer)
            inside = frame.x0 <= box.x0 and box.x1 <= frame.x1 and frame.y0 <= box.y0 and box.y1 <= frame.y1
            if inside and not any(box.overlaps(other) for other in taken):
                break
            if k < len(LABEL_SPOTS) - 1:
                label.remove()
            else:  # nowhere free: the first spot
                label.remove()
                offset, ha, va = LABEL_SPOTS[0]
                label = ax.annotate(text, (x, y), xytext=offset, textcoords="offset points", fontsize=fontsize,
                                    ha=ha, va=va)  # fmt: skip
                box = label.get_window_extent(renderer)
        taken.append(box)
        texts.append(label)
    return texts


#: The page's table of both speed laws per arm (:func:`law_profile_rows`).
LAW_PAGE_COLUMNS = ("arm", "paper's law v [m/s]", "paper's law cycle [s]", "paper's law binds",
                    "fastest law cycle [s]", "ratio", "fastest law binds")  # fmt: skip


def law_profile_rows(laws: Sequence[Any]) -> list[tuple[str, ...]]:
    """One row of :data:`LAW_PAGE_COLUMNS` per :class:`loopkin.feasibility.LawProfile`."""
    rows: list[tuple[str, ...]] = []
    for law in laws:
        feasible = law.paper_cycle_time is not None
        rows.append((law.arm, _num(law.paper_v, 5) if feasible else "infeasible",
                     _num(law.paper_cycle_time, 5) if feasible else "-", law.paper_binding,
                     _num(law.cycle_time, 5), "-" if law.ratio is None else f"{law.ratio:.3f}",
                     law_binds(law.binding)))  # fmt: skip
    return rows


def fig_speed_laws(laws: Sequence[Any]) -> Any:
    """Tool speed against the distance along the path, one panel per arm: the paper's law at its fastest feasible
    constant speed (its binding limit marked) and the fastest law, with the stretches where each limit binds the
    fastest law as bars under the speed axis (:class:`loopkin.feasibility.LawProfile`, computed by the caller)."""
    from matplotlib.ticker import MaxNLocator

    from loopkin.output.plots import new_figure

    fig, grid = new_figure(max(len(laws), 1), 1, height=2.6)
    axes = grid[:, 0]
    for ax, law in zip(axes, laws, strict=False):
        top = float(max(np.max(law.speed), np.max(law.paper_speed) if law.paper_speed is not None else 0.0)) * 1.08
        if law.paper_speed is not None:
            ax.plot(law.paper_distance * 1e3, law.paper_speed, color="C0", lw=1.2,
                    label=f"paper's law at {law.paper_v:.4g} m/s: {law.paper_cycle_time:.4g} s")  # fmt: skip
            if law.paper_binding_distance is not None:
                at = float(np.interp(law.paper_binding_distance, law.paper_distance, law.paper_speed))
                ax.plot([law.paper_binding_distance * 1e3], [at], ls="none", marker="o", ms=5, color="C0",
                        label=f"it binds: {law.paper_binding}")  # fmt: skip
        ax.plot(law.distance * 1e3, law.speed, color="C3", lw=1.2, label=f"fastest law: {law.cycle_time:.4g} s")
        height = 0.1 * top
        for k, b in enumerate(law.binding):
            bars = [(lo * 1e3, (hi - lo) * 1e3) for lo, hi in b["stretches"]]
            ax.broken_barh(bars, (-(k + 1) * height * 1.2, height), color=f"C{(k + 4) % 10}",
                           label=f"fastest law binds: {b['joint']} {b['quantity']}")  # fmt: skip
        ax.set_ylim(-(len(law.binding) + 0.2) * height * 1.2, top)
        ax.set_yticks([v for v in MaxNLocator(5).tick_values(0.0, top) if 0.0 <= v <= top])
        ax.axhline(0.0, color="0.3", lw=0.6)
        ax.set_ylabel("tool speed [m/s]")
        paper = ("no constant speed feasible" if law.paper_cycle_time is None else
                 f"paper's law {law.paper_cycle_time:.4g} s")  # fmt: skip
        ax.set_title(f"{law.arm}: {paper}, fastest law {law.cycle_time:.4g} s", fontsize=9)
        ax.grid(True, lw=0.3)
        ax.legend(fontsize=6.5, loc="center left", bbox_to_anchor=(1.01, 0.5))
    axes[-1].set_xlabel("distance along the path [mm]")
    fig.suptitle("Tool speed along the path: the paper's law against the fastest law", fontsize=10)
    return fig


#: The most swept radii :func:`fig_radius` labels one by one on its log axis.
RADIUS_TICKS = 12


def fig_radius(sweeps: Sequence[Any], paper_radius: float | None = None) -> Any:
    """Fastest feasible v_max and cycle time against the loop radius, one line per arm (the effect of loop size the
    paper's conclusion leaves open, kinematically and dynamically within the limits)."""
    from matplotlib.ticker import ScalarFormatter

    from loopkin.output.plots import new_figure

    fig, ax = new_figure(2, 1, height=3.0)
    for k, s in enumerate(sweeps):
        ax[0, 0].plot(s.radius * 1e3, s.v_max, marker="o", ms=3, color=f"C{k}", label=s.arm)
        ax[1, 0].plot(s.radius * 1e3, s.cycle_time, marker="o", ms=3, color=f"C{k}", label=s.arm)
    swept = sorted({float(r) * 1e3 for s in sweeps for r in s.radius})
    for a in ax[:, 0]:
        if paper_radius is not None:
            a.axvline(paper_radius * 1e3, color="0.5", lw=0.8, ls="--", label="the paper's R")
        a.set_xscale("log")
        if 0 < len(swept) <= RADIUS_TICKS:  # the swept radii, one size of label (no "9" beside a larger "10")
            a.set_xticks(swept, labels=[f"{r:.3g}" for r in swept])
            a.set_xticks([], minor=True)
        else:
            a.xaxis.set_major_formatter(ScalarFormatter())
            a.xaxis.set_minor_formatter(ScalarFormatter())
            a.tick_params(axis="x", which="minor", labelsize=7)
        a.grid(True, lw=0.3, which="both")
        a.legend(fontsize=8, loc="best")
    ax[0, 0].set_ylabel("fastest feasible v_max [m/s]")
    ax[1, 0].set_ylabel("cycle time [s]")
    ax[1, 0].set_xlabel("loop radius R [mm]")
    ax[0, 0].set_title("Effect of loop size: fastest feasible speed and cycle time")
    return fig


def feasibility_section(folder: Any, report: FeasibilityReport, *, overwrite: bool) -> tuple[str, list[Any]]:
    """The demo's "how fast / which corner" section of ``report`` (computed by the caller:
    :func:`loopkin.demo_run.feasibility_report`): writes ``feasibility.json``, ``compare.csv``,
    ``which_corner.png`` and, when the loop was swept, ``loop_size.png`` into ``folder`` and returns the HTML and
    the files written."""
    import html
    import json
    from pathlib import Path

    from loopkin.output.files import atomic_write, atomic_write_text
    from loopkin.output.plots import save_figure
    from loopkin.output.records import html_table

    folder = Path(folder)
    comparison = report.comparison
    written: list[Path] = []
    if report.sweeps:
        written.append(save_figure(fig_radius(report.sweeps, report.loop_radius), folder / "loop_size.png",
                                   overwrite=overwrite))  # fmt: skip
    written.append(save_figure(fig_tradeoff(comparison), folder / "which_corner.png", overwrite=overwrite))
    if report.laws:
        written.append(save_figure(fig_speed_laws(report.laws), folder / "speed_laws.png", overwrite=overwrite))
        laws_text = json.dumps([law.record() for law in report.laws], indent=2) + "\n"
        written.append(atomic_write_text(folder / "speed_laws.json", laws_text, parameter="out", overwrite=overwrite))
    written.append(atomic_write(folder / "compare.csv", lambda h: write_compare_csv(h, comparison), parameter="out",
                                overwrite=overwrite))  # fmt: skip
    text = json.dumps(report.record(), indent=2) + "\n"
    written.append(atomic_write_text(folder / "feasibility.json", text, parameter="out", overwrite=overwrite))

    def pre(block: str) -> str:
        return f"<pre>{html.escape(block)}</pre>"

    captions = {
        "which_corner": "Which corner: cycle time at the fastest feasible speed against the largest deviation from "
        "the sharp corner, one marker per strategy (shape) and arm (colour).",
        "loop_size": "Effect of loop size: the fastest feasible v_max and the cycle time against the loop radius, "
        "per arm (the paper's R dashed).",
        "speed_laws": "Tool speed along the path, per arm: the paper's law at its fastest feasible constant speed "
        "(the limit that binds it marked) against the fastest law, time-optimal under the same limits; the bars "
        "under the axis show where each limit binds the fastest law.",
    }
    budget, speed = report.budget, report.common_speed
    notes = "\n\n".join(compare_notes(comparison))  # the paragraphs under the table (compare_text: strategy_notes)
    laws = ""
    if report.laws:
        laws = f"""<h3>The paper's law against the fastest law</h3>
<p>The paper's law moves at one constant speed, the arm's fastest feasible one, so one limit binds at one instant;
the fastest law (<code>--speed-law fastest</code>) retimes the same path under the same limits so that some limit
binds all along it (<code>loopkin compare --speed-law fastest</code> does so for every corner strategy). Data:
<a href="speed_laws.json">speed_laws.json</a>.</p>
{html_table(LAW_PAGE_COLUMNS, law_profile_rows(report.laws))}
"""
    figures = "".join(f'<figure><img src="{p.name}" alt="{p.stem}"><figcaption>{html.escape(captions[p.stem])}'
                      "</figcaption></figure>" for p in written if p.suffix == ".png")  # fmt: skip
    section = f"""<h2>How fast / which corner</h2>
<p>The fastest feasible v_max of each arm on this path, in closed form over 1 m/s-scaled samples and refined between
them (<code>loopkin fit</code>); the base placement that maximises it (<code>loopkin place</code>, here with a small
search budget: {budget}); and the corner strategies compared, each at its own fastest feasible speed and all at
v_max = {speed:g} m/s (<code>loopkin compare</code>). Data: <a href="feasibility.json">feasibility.json</a>,
<a href="compare.csv">compare.csv</a>.</p>
<h3>Fastest feasible speed</h3>
{html_table(FIT_COLUMNS, fit_rows(report.fits))}
<h3>Base placement</h3>
{pre(place_text(report.placements))}
<h3>Corner strategies</h3>
{html_table(COMPARE_COLUMNS, compare_rows(comparison))}
{pre(notes)}
{laws}{figures}
"""
    return section, written
