"""The study's figures draw what was swept: read back from the Matplotlib artists, not from pixels."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from matplotlib.collections import QuadMesh
from matplotlib.figure import Figure
from matplotlib.text import Text

from loopkin.study import figures


def _rows(radii: list[float], speeds: list[float], stiffness: list[float]) -> list[dict[str, Any]]:
    """Synthetic ok rows: path error ∝ v²/R, miss at M ∝ v/R (values only need to be positive and distinct)."""
    return [
        {
            "arm": "scara",
            "stiffness": k,
            "radius": r,
            "vmax": v,
            "status": "ok",
            "path_max": 1e-6 * v**2 / r * (1 + i),
            "miss_M1": 1e-7 * v / r,
            "miss_M2": 2e-7 * v / r,
        }
        for i, k in enumerate(stiffness)
        for r in radii
        for v in speeds
    ]


def _heatmaps(rows: list[dict[str, Any]], tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> dict[str, Figure]:
    import loopkin.output.plots as plots

    saved: dict[str, Figure] = {}
    real = plots.save_figure

    def keep(fig: Figure, path: Path, *, overwrite: bool = False) -> Path:
        saved[Path(path).name] = fig
        return real(fig, path, overwrite=overwrite)

    monkeypatch.setattr(plots, "save_figure", keep)
    figures.write_figures(tmp_path, rows)
    return {name: fig for name, fig in saved.items() if name.startswith("heatmap_")}


def _drawn_panel(ax: Any, radii: list[float], speeds: list[float]) -> None:
    """One panel shows every swept point: a mesh of (speeds, radii) finite cells with a non-zero area, or, when one
    axis has a single value, a line through every value of the other, finite and inside the axis limits."""
    meshes = [c for c in ax.collections if isinstance(c, QuadMesh)]
    if meshes:
        (mesh,) = meshes
        data = np.ma.getdata(mesh.get_array()).reshape(len(speeds), len(radii))
        assert np.isfinite(data).all() and (data > 0).all(), data
        coords = mesh.get_coordinates()  # (rows + 1, cols + 1, 2) cell corners [mm, m/s]
        assert coords.shape == (len(speeds) + 1, len(radii) + 1, 2), coords.shape
        widths, heights = np.diff(coords[..., 0], axis=1), np.diff(coords[..., 1], axis=0)
        assert (widths > 0).all() and (heights > 0).all(), (widths, heights)  # each cell has an area
        return
    (line,) = ax.lines
    x, y = (np.asarray(a, dtype=float) for a in line.get_data())
    n = len(radii) if len(speeds) == 1 else len(speeds)
    assert x.shape == y.shape == (n,) and np.isfinite(y).all() and (y > 0).all(), (x, y)
    lo, hi = ax.get_ylim()
    assert lo <= y.min() and y.max() <= hi and lo < hi, (lo, hi, y)


@pytest.mark.parametrize(
    ("radii", "speeds"),
    [
        ([0.006, 0.012], [0.25]),  # `study tracking --arm scara --radius 0.006:0.012:2 --vmax 0.25` (the issue)
        ([0.009], [0.2, 0.25, 0.3]),  # one radius, several speeds
        ([0.006, 0.009, 0.012], [0.2, 0.3]),
    ],  # both swept: the heatmap proper
)
def test_heatmaps_draw_every_swept_point(
    radii: list[float], speeds: list[float], tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    heatmaps = _heatmaps(_rows(radii, speeds, [1.0, 4.0]), tmp_path, monkeypatch)
    assert sorted(heatmaps) == ["heatmap_scara_k1.png", "heatmap_scara_k4.png"]
    for fig in heatmaps.values():
        panels = [ax for ax in fig.axes if ax.get_label() != "<colorbar>"]
        assert len(panels) == 2
        for ax in panels:
            _drawn_panel(ax, radii, speeds)
            assert ax.get_title() and ax.get_xlabel() and ax.get_ylabel()
        _titles_apart_and_inside(fig)


def _titles_apart_and_inside(fig: Any) -> None:
    """The figure's title and the two panels' titles, as the renderer lays them out: no two boxes overlap (1 px
    apart at least) and each lies inside the figure (the demo's first figures had the panels' long titles run
    into each other and off the right edge)."""
    renderer = fig.canvas.get_renderer()
    fig.draw_without_rendering()
    heading = [t for t in fig.findobj(Text) if t.get_text() and t.get_text() == fig.get_suptitle()]
    texts = heading[:1] + [ax.title for ax in fig.axes if ax.get_label() != "<colorbar>"]
    boxes = [t.get_window_extent(renderer) for t in texts]
    assert len(boxes) == 3, "a figure title and two panel titles"
    width, height = fig.bbox.width, fig.bbox.height
    for i, a in enumerate(boxes):
        assert a.x0 >= 0 and a.y0 >= 0 and a.x1 <= width and a.y1 <= height, (a, width, height)
        for b in boxes[i + 1 :]:
            apart = a.x1 + 1 <= b.x0 or b.x1 + 1 <= a.x0 or a.y1 + 1 <= b.y0 or b.y1 + 1 <= a.y0
            assert apart, (a, b)


def test_a_single_point_still_draws(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    heatmaps = _heatmaps(_rows([0.009], [0.25], [math.inf]), tmp_path, monkeypatch)
    (fig,) = heatmaps.values()
    for ax in fig.axes:
        _drawn_panel(ax, [0.009], [0.25])
