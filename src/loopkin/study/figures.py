"""Figures and summary of a tracking sweep: heatmaps over radius × speed per arm and stiffness, error vs loop radius
at the paper's speed, and the smallest radius that keeps the largest path error within a tolerance.

matplotlib is imported inside :func:`write_figures` (object API, Agg canvas, as in :mod:`loopkin.output.plots`).
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from loopkin.output.files import atomic_write_text
from loopkin.paper import PAPER_VMAX

if TYPE_CHECKING:
    from matplotlib.figure import Figure

#: Default tolerance on the largest path error [m]: 0.05 mm, the order of the ISO 9283 pose repeatability that
#: makers state for arms of this size (±0.02-0.05 mm).
TOLERANCE = 5e-5


def _ok(rows: Sequence[dict[str, Any]]) -> list[dict[str, Any]]:
    return [r for r in rows if r["status"] == "ok"]


def _label(stiffness: float) -> str:
    return "rigid" if math.isinf(stiffness) else f"K×{stiffness:g}"


def _slug(stiffness: float) -> str:
    return "rigid" if math.isinf(stiffness) else f"k{stiffness:g}"


def miss_at_M(row: dict[str, Any]) -> float:
    """The larger of the two miss distances at M [m]."""
    return float(max(row["miss_M1"], row["miss_M2"]))


def smallest_radius(rows: Sequence[dict[str, Any]], tolerance: float) -> float | None:
    """Among ``rows`` of one arm, stiffness and speed, the smallest swept radius r such that every swept radius ≥ r
    keeps ``path_max`` ≤ ``tolerance`` (a failed point counts as exceeding it); None if even the largest does not."""
    by_radius = sorted(rows, key=lambda r: r["radius"])
    best = None
    for row in reversed(by_radius):
        if row["status"] != "ok" or not row["path_max"] <= tolerance:
            break
        best = float(row["radius"])
    return best


def summary(rows: Sequence[dict[str, Any]], tolerance: float = TOLERANCE) -> dict[str, Any]:
    """Per arm and stiffness, per speed: the smallest radius within ``tolerance`` and the error range swept."""
    out: dict[str, Any] = {"tolerance": tolerance, "arms": {}}
    for arm in sorted({r["arm"] for r in rows}):
        per_arm: dict[str, Any] = {}
        for k in sorted({r["stiffness"] for r in rows if r["arm"] == arm}):
            per_k = []
            for v in sorted({r["vmax"] for r in rows if r["arm"] == arm and r["stiffness"] == k}):
                cell = [r for r in rows if r["arm"] == arm and r["stiffness"] == k and r["vmax"] == v]
                good = _ok(cell)
                per_k.append(
                    {
                        "vmax": v,
                        "smallest_radius": smallest_radius(cell, tolerance),
                        "radii": [min(r["radius"] for r in cell), max(r["radius"] for r in cell)],
                        "path_max_range": [min(r["path_max"] for r in good), max(r["path_max"] for r in good)]
                        if good
                        else None,
                        "failed": len(cell) - len(good),
                    }
                )
            per_arm[_label(k)] = per_k
        out["arms"][arm] = per_arm
    return out


def summary_markdown(s: dict[str, Any]) -> str:
    tol = s["tolerance"]
    lines = [f"# Smallest loop radius with the largest path error ≤ {tol * 1e3:g} mm", ""]
    for arm, per_arm in s["arms"].items():
        lines += [
            f"## {arm}",
            "",
            "| stiffness | v_max [m/s] | smallest R [mm] | path error swept [mm] | failed |",
            "|---|---|---|---|---|",
        ]
        for label, per_k in per_arm.items():
            for cell in per_k:
                r = cell["smallest_radius"]
                lo, hi = cell["radii"]
                radius = (
                    f"> {hi * 1e3:.3g} (none swept)"
                    if r is None
                    else f"≤ {r * 1e3:.3g} (smallest swept)"
                    if r == lo
                    else f"{r * 1e3:.3g}"
                )
                rng = cell["path_max_range"]
                span = "—" if rng is None else f"{rng[0] * 1e3:.3g} – {rng[1] * 1e3:.3g}"
                lines.append(f"| {label} | {cell['vmax']:g} | {radius} | {span} | {cell['failed']} |")
        lines.append("")
    return "\n".join(lines)


def _paper_speed(speeds: Sequence[float]) -> float:
    return min(speeds, key=lambda v: abs(v - PAPER_VMAX))


MEASURES: tuple[tuple[str, Callable[[dict[str, Any]], float]], ...] = (
    ("largest path error", lambda r: float(r["path_max"])),
    ("miss at M", miss_at_M),
)


def heatmap_figure(arm: str, stiffness: float, cell: Sequence[dict[str, Any]]) -> Figure:
    """The two panels (largest path error, miss at M) of one arm and stiffness over radius × speed.

    Parameters
    ----------
    arm, stiffness
        The arm's name and the joint stiffness factor (``inf``: rigid), for the titles.
    cell
        The sweep's ``ok`` rows of that arm and stiffness (keys ``radius`` [m], ``vmax`` [m/s], ``path_max`` [m],
        ``miss_M1``, ``miss_M2`` [m]).

    Returns
    -------
    Figure
        With both radius and speed swept, a ``pcolormesh`` per panel on a log colour scale [mm], cells centred on
        the swept values (shape (speeds, radii)); with one of them a single value, a line plot of the measure [mm]
        over the other (log scale where every value is positive): a one-row heatmap would have no height.

    Example
    -------
    >>> rows = [{"radius": r, "vmax": 0.25, "path_max": 1e-5 * r / 0.006, "miss_M1": 0.0, "miss_M2": 1e-6}
    ...         for r in (0.006, 0.012)]
    >>> fig = heatmap_figure("scara", 1.0, rows)
    >>> [len(ax.lines) for ax in fig.axes]
    [1, 1]
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.colors import LogNorm
    from matplotlib.figure import Figure

    radii = sorted({r["radius"] for r in cell})
    speeds = sorted({r["vmax"] for r in cell})
    fig = Figure(figsize=(10, 3.8), layout="constrained")
    FigureCanvasAgg(fig)
    heading = f"{arm}, {_label(stiffness)}"  # the figure's title; each panel's is its measure alone
    if len(speeds) == 1:
        heading += f" at v_max = {speeds[0]:g} m/s"
    elif len(radii) == 1:
        heading += f" at R = {radii[0] * 1e3:.3g} mm"
    fig.suptitle(heading)
    for ax, (title, value) in zip(fig.subplots(1, 2), MEASURES, strict=True):
        grid = np.full((len(speeds), len(radii)), np.nan)
        for r in cell:
            grid[speeds.index(r["vmax"]), radii.index(r["radius"])] = value(r) * 1e3
        positive = grid[np.isfinite(grid) & (grid > 0)]
        if len(speeds) > 1 and len(radii) > 1:
            norm = LogNorm(vmin=positive.min(), vmax=positive.max()) if positive.size else None
            image = ax.pcolormesh(np.array(radii) * 1e3, speeds, grid, shading="nearest", norm=norm)
            fig.colorbar(image, ax=ax, label=f"{title} [mm]")
            ax.set(xlabel="loop radius R [mm]", ylabel="v_max [m/s]", title=title)
            continue
        if len(speeds) == 1:
            x, y, xlabel = np.array(radii) * 1e3, grid[0], "loop radius R [mm]"
        else:
            x, y, xlabel = np.array(speeds), grid[:, 0], "v_max [m/s]"
        ax.plot(x, y, "o-")
        if positive.size == np.isfinite(y).sum() and positive.size:
            ax.set_yscale("log")
        ax.set(xlabel=xlabel, ylabel=f"{title} [mm]", title=title)
    return fig


def write_figures(folder: Path, rows: Sequence[dict[str, Any]], tolerance: float = TOLERANCE) -> list[Path]:
    """Heatmaps, error-vs-radius plots, ``summary.md`` and ``summary.json`` into ``folder`` (replacing them)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    from loopkin.output.plots import save_figure

    folder = Path(folder)
    written: list[Path] = []
    good = _ok(rows)
    for arm in sorted({r["arm"] for r in good}):
        mine = [r for r in good if r["arm"] == arm]
        for k in sorted({r["stiffness"] for r in mine}):
            cell = [r for r in mine if r["stiffness"] == k]
            fig = heatmap_figure(arm, k, cell)
            stem = f"heatmap_{arm}_{_slug(k)}"
            written.append(save_figure(fig, folder / f"{stem}.png", overwrite=True))
        speeds_all = sorted({r["vmax"] for r in mine})
        v = _paper_speed(speeds_all)
        fig = Figure(figsize=(6, 4), layout="constrained")
        FigureCanvasAgg(fig)
        ax = fig.subplots()
        for k in sorted({r["stiffness"] for r in mine}):
            line = sorted((r for r in mine if r["stiffness"] == k and r["vmax"] == v), key=lambda r: r["radius"])
            ax.loglog(
                [r["radius"] * 1e3 for r in line],
                [max(r["path_max"], 1e-12) * 1e3 for r in line],
                "o-",
                label=_label(k),
            )
        ax.axhline(tolerance * 1e3, color="k", ls=":", lw=1, label=f"tolerance {tolerance * 1e3:g} mm")
        ticks = sorted({r["radius"] * 1e3 for r in mine})
        if len(ticks) <= 8:  # the swept radii, in plain millimetres on the log axis
            ax.set_xticks(ticks, labels=[f"{t:.3g}" for t in ticks])
            ax.set_xticks([], minor=True)
        ax.set(xlabel="loop radius R [mm]", ylabel="largest path error [mm]", title=f"{arm} at v_max = {v:g} m/s")
        ax.legend(fontsize=8)
        written.append(save_figure(fig, folder / f"error_vs_radius_{arm}.png", overwrite=True))
    s = summary(rows, tolerance)
    written.append(
        atomic_write_text(folder / "summary.json", json.dumps(s, indent=2) + "\n", parameter="out", overwrite=True)
    )
    written.append(
        atomic_write_text(folder / "summary.md", summary_markdown(s) + "\n", parameter="out", overwrite=True)
    )
    return written
