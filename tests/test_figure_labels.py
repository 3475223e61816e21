"""Figure labels that do not overlap (issue 23), measured as Matplotlib lays them out: the boxes the renderer reports
(``get_window_extent``) after the figure is drawn at the resolution it is saved at."""

from __future__ import annotations

from itertools import combinations
from types import SimpleNamespace
from typing import Any

import numpy as np

from loopkin.output.feasibility_figures import fig_radius, fig_tradeoff
from loopkin.output.plots import DPI

#: The fastest feasible speed of each strategy on the paper's three arms (`loopkin compare` on main, 2026-12-22):
#: (arm, strategy, v [m/s], largest deviation [m], cycle time [s]); near-equal markers, as in the demo's figure.
FASTEST = [
    ("anthropomorphic", "loop", 0.818941, 0.02894, 0.24839),
    ("anthropomorphic", "clothoid_loop", 0.818943, 0.02859, 0.24672),
    ("anthropomorphic", "blend", 0.641752, 0.002236, 0.17711),
    ("anthropomorphic", "stop", 0.889209, 1.11e-16, 0.1476),
    ("scara", "loop", 0.774315, 0.02894, 0.26271),
    ("scara", "clothoid_loop", 0.762757, 0.02859, 0.26489),
    ("scara", "blend", 0.550791, 0.002236, 0.20636),
    ("scara", "stop", 1.22563, 1.11e-16, 0.10709),
    ("cartesian", "loop", 1.0, 0.02894, 0.20342),
    ("cartesian", "clothoid_loop", 1.0, 0.02859, 0.20205),
    ("cartesian", "blend", 0.696397, 0.002236, 0.16321),
    ("cartesian", "stop", 1.0, 1.11e-16, 0.13125),
]
#: Pixels [px at the saved DPI] two neighbouring labels keep between them at least.
GAP = 2.0


def _comparison() -> Any:
    rows = [SimpleNamespace(arm=a, strategy=s, v=v, max_deviation=d, cycle_time=c) for a, s, v, d, c in FASTEST]
    fits = {(r.strategy, r.arm): SimpleNamespace(feasible=True) for r in rows}
    return SimpleNamespace(fastest=rows, fits=fits)


def _boxes(fig: Any, texts: list[Any]) -> list[Any]:
    fig.set_dpi(DPI)
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    return [t.get_window_extent(renderer) for t in texts if t.get_visible() and t.get_text()]


def _apart(a: Any, b: Any) -> bool:
    """Whether boxes a and b keep :data:`GAP` pixels between them in x or in y."""
    return a.x1 + GAP <= b.x0 or b.x1 + GAP <= a.x0 or a.y1 + GAP <= b.y0 or b.y1 + GAP <= a.y0


def test_which_corner_speed_labels_do_not_overlap() -> None:
    fig = fig_tradeoff(_comparison())
    (ax,) = fig.axes
    texts = [t for t in ax.texts if t.get_text().endswith("m/s")]
    assert sorted(t.get_text() for t in texts) == sorted(f"{v:.3g} m/s" for _, _, v, _, _ in FASTEST)
    boxes = _boxes(fig, texts)
    frame = ax.get_window_extent(fig.canvas.get_renderer())
    legend = ax.get_legend().get_window_extent(fig.canvas.get_renderer())
    for (ta, a), (tb, b) in combinations(zip(texts, boxes, strict=True), 2):
        assert _apart(a, b), f"{ta.get_text()!r} {a} overlaps {tb.get_text()!r} {b}"
    for t, box in zip(texts, boxes, strict=True):
        assert frame.contains(box.x0, box.y0) and frame.contains(box.x1, box.y1), (t.get_text(), box, frame)
        assert not box.overlaps(legend), (t.get_text(), box, legend)
        # each label stays by its own marker: its box within 30 px (at 200 dpi) of the point it names
        x, y = ax.transData.transform(t.xy)
        gap = np.hypot(max(box.x0 - x, 0, x - box.x1), max(box.y0 - y, 0, y - box.y1))
        assert gap <= 30.0 * DPI / 200, (t.get_text(), gap)


def test_loop_size_tick_labels_do_not_crowd() -> None:
    radius = 0.0089443 * np.array([0.25, 0.5, 1.0, 2.0, 4.0])  # the demo's sweep (× the paper's R)
    sweeps = [
        SimpleNamespace(
            arm=a,
            radius=radius,
            v_max=np.linspace(0.4, 1.0, 5) + k * 0.1,
            cycle_time=np.linspace(0.3, 0.2, 5) + k * 0.05,
        )
        for k, a in enumerate(("anthropomorphic", "scara", "cartesian"))
    ]
    fig = fig_radius(sweeps, paper_radius=0.0089443)
    for ax in fig.axes:
        labels = [t for t in ax.get_xticklabels(minor=False) + ax.get_xticklabels(minor=True) if t.get_text()]
        inside = [t for t in labels if ax.get_xlim()[0] <= t.get_position()[0] <= ax.get_xlim()[1]]
        boxes = _boxes(fig, inside)
        assert len({t.get_fontsize() for t in inside}) == 1, "one size of tick label"
        for (ta, a), (tb, b) in combinations(zip(inside, boxes, strict=True), 2):
            assert _apart(a, b), f"{ta.get_text()!r} {a} crowds {tb.get_text()!r} {b}"
        assert "8.94" in [t.get_text() for t in inside], "the paper's R is a labelled tick"
