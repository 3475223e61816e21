"""Figures of ``loopkin compare`` and the demo's "how fast / which corner" section, which writes them with the
tables of :mod:`loopkin.output.feasibility`, :mod:`~loopkin.output.compare_tables` and
:mod:`~loopkin.output.speed_law_tables` (matplotlib imported by the figure functions only)."""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from loopkin.output.compare_tables import COMPARE_COLUMNS, compare_notes, compare_rows, write_compare_csv
from loopkin.output.feasibility import FIT_COLUMNS, fit_rows, place_text
from loopkin.output.speed_law_tables import LAW_PAGE_COLUMNS, law_profile_rows

if TYPE_CHECKING:
    from loopkin.feasibility.report import FeasibilityReport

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
        a.scatter(
            r.max_deviation * 1e3,
            r.cycle_time,
            marker=_MARKERS.get(r.strategy, "D"),
            s=60,
            color=colour,
            edgecolor="k",
            lw=0.5,
            label=f"{r.arm} / {r.strategy}",
        )
    deviations = [r.max_deviation * 1e3 for r in comparison.fastest]
    if deviations:
        right = 1.2 * max(deviations) + 1e-3
        a.set_xlim(-0.04 * right, right)  # markers at 0 (a stop passes through the corner) stay whole
    a.ticklabel_format(useOffset=False)
    none = [f"{arm}/{s}" for (s, arm), f in comparison.fits.items() if not f.feasible]
    a.set_xlabel("largest deviation from the sharp corner [mm]")
    a.set_ylabel("cycle time at the fastest feasible speed [s]")
    a.set_title(
        "Which corner: cycle time vs corner deviation" + (f"\n(no feasible speed: {', '.join(none)})" if none else ""),
        fontsize=10,
    )
    a.grid(True, lw=0.3)
    legend = a.legend(fontsize=7, loc="best")
    place_labels(
        fig, a, [(f"{r.v:.3g} m/s", r.max_deviation * 1e3, r.cycle_time) for r in comparison.fastest], avoid=[legend]
    )
    return fig


#: Where :func:`place_labels` tries a label, in order: offsets [points] from its point and the alignment there
#: (right and up first, as before), then further up and down.
LABEL_SPOTS = tuple(
    ((dx, dy), ("left" if dx > 0 else "right"), ("bottom" if dy >= 0 else "top"))
    for dy in (3, -3, 11, -11, 19, -19, 27, -27)
    for dx in (4, -4)
)


def place_labels(
    fig: Any, ax: Any, labels: Sequence[tuple[str, float, float]], *, avoid: Sequence[Any] = (), fontsize: float = 7
) -> list[Any]:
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
            label = ax.annotate(
                text, (x, y), xytext=offset, textcoords="offset points", fontsize=fontsize, ha=ha, va=va
            )
            box = label.get_window_extent(renderer)
            inside = frame.x0 <= box.x0 and box.x1 <= frame.x1 and frame.y0 <= box.y0 and box.y1 <= frame.y1
            if inside and not any(box.overlaps(other) for other in taken):
                break
            if k < len(LABEL_SPOTS) - 1:
                label.remove()
            else:  # nowhere free: the first spot
                label.remove()
                offset, ha, va = LABEL_SPOTS[0]
                label = ax.annotate(
                    text, (x, y), xytext=offset, textcoords="offset points", fontsize=fontsize, ha=ha, va=va
                )
                box = label.get_window_extent(renderer)
        taken.append(box)
        texts.append(label)
    return texts


#: The page's table of both speed laws per arm (:func:`law_profile_rows`).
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
            ax.plot(
                law.paper_distance * 1e3,
                law.paper_speed,
                color="C0",
                lw=1.2,
                label=f"paper's law at {law.paper_v:.4g} m/s: {law.paper_cycle_time:.4g} s",
            )
            if law.paper_binding_distance is not None:
                at = float(np.interp(law.paper_binding_distance, law.paper_distance, law.paper_speed))
                ax.plot(
                    [law.paper_binding_distance * 1e3],
                    [at],
                    ls="none",
                    marker="o",
                    ms=5,
                    color="C0",
                    label=f"it binds: {law.paper_binding}",
                )
        ax.plot(law.distance * 1e3, law.speed, color="C3", lw=1.2, label=f"fastest law: {law.cycle_time:.4g} s")
        height = 0.1 * top
        for k, b in enumerate(law.binding):
            bars = [(lo * 1e3, (hi - lo) * 1e3) for lo, hi in b["stretches"]]
            ax.broken_barh(
                bars,
                (-(k + 1) * height * 1.2, height),
                color=f"C{(k + 4) % 10}",
                label=f"fastest law binds: {b['joint']} {b['quantity']}",
            )
        ax.set_ylim(-(len(law.binding) + 0.2) * height * 1.2, top)
        ax.set_yticks([v for v in MaxNLocator(5).tick_values(0.0, top) if 0.0 <= v <= top])
        ax.axhline(0.0, color="0.3", lw=0.6)
        ax.set_ylabel("tool speed [m/s]")
        paper = (
            "no constant speed feasible"
            if law.paper_cycle_time is None
            else f"paper's law {law.paper_cycle_time:.4g} s"
        )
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
        written.append(
            save_figure(fig_radius(report.sweeps, report.loop_radius), folder / "loop_size.png", overwrite=overwrite)
        )
    written.append(save_figure(fig_tradeoff(comparison), folder / "which_corner.png", overwrite=overwrite))
    if report.laws:
        written.append(save_figure(fig_speed_laws(report.laws), folder / "speed_laws.png", overwrite=overwrite))
        laws_text = json.dumps([law.record() for law in report.laws], indent=2) + "\n"
        written.append(atomic_write_text(folder / "speed_laws.json", laws_text, parameter="out", overwrite=overwrite))
    written.append(
        atomic_write(
            folder / "compare.csv", lambda h: write_compare_csv(h, comparison), parameter="out", overwrite=overwrite
        )
    )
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
    figures = "".join(
        f'<figure><img src="{p.name}" alt="{p.stem}"><figcaption>{html.escape(captions[p.stem])}</figcaption></figure>'
        for p in written
        if p.suffix == ".png"
    )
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
