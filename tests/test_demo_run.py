"""The demo's feasibility section: computed by the caller (loopkin.demo_run), only drawn and written by
loopkin.output.feasibility, its text rendered in parts rather than cut out of a formatted report."""

from __future__ import annotations

import ast
import html
import json
from pathlib import Path

import numpy as np

from loopkin.feasibility import FeasibilityReport, compare, corner_plans, fit, radius_sweep
from loopkin.output.compare_tables import (
    COMPARE_TABLE_NOTE,
    compare_notes,
    compare_text,
    strategy_notes,
)
from loopkin.output.feasibility_figures import feasibility_section
from loopkin.paths.polyline import plan_polyline
from loopkin.robots import load_arm
from paper_corner import DELTA, VMAX, B, E, M


def _report() -> FeasibilityReport:
    """A small report of the SCARA on the paper's corner: two strategies, 200 samples, two radii, no placement."""
    arm = load_arm("scara")
    plans, missing = corner_plans([B, M, E], ("loop", "stop"), vmax=VMAX, delta=DELTA)
    plans, missing = {"loop": plans["loop"]}, {**missing, "stop": "left out here (a test of the notes)"}
    comparison = compare(plans, [arm], np.array([B, M, E]), common_speed=VMAX, fit_samples=200, missing=missing)
    radius = float(plans["loop"].corners[0].geometry["R"])
    sweeps = (
        radius_sweep(
            lambda R: plan_polyline([B, M, E], "loop", vmax=VMAX, radius=R), arm, [radius, 2 * radius], fit_samples=200
        ),
    )
    fits = (fit(plans["loop"], arm, fit_samples=200),)
    return FeasibilityReport(fits, (), comparison, sweeps, radius, VMAX, "no search (a test)")


def test_the_section_draws_and_writes_the_report_it_is_given(tmp_path: Path) -> None:
    """feasibility.json is the report's record exactly; the page shows the notes under the comparison's table:
    the strategies' notes word for word as compare_text prints them (there wrapped to 100 columns, under its two
    tables), then how to read the page's joint columns; the budget and the common speed; the four files are
    written, loop_size.png only when the loop was swept."""
    report = _report()
    section, written = feasibility_section(tmp_path, report, overwrite=False)
    assert sorted(p.name for p in written) == ["compare.csv", "feasibility.json", "loop_size.png", "which_corner.png"]
    assert json.loads((tmp_path / "feasibility.json").read_text()) == json.loads(json.dumps(report.record()))
    notes = compare_notes(report.comparison)
    assert notes == [*strategy_notes(report.comparison), COMPARE_TABLE_NOTE]
    printed = compare_text(report.comparison).split("\n\n")
    assert [" ".join(p.split()) for p in printed[-len(notes) : -1]] == notes[:-1]  # the text's last note: its own
    shown = html.escape("\n\n".join(notes))
    assert f"<pre>{shown}</pre>" in section
    assert any(n.startswith("stop: not compared (left out here") for n in notes)
    assert "search budget: no search (a test))" in section and "v_max = 0.25 m/s" in section
    assert "stop: not compared (left out here (a test of the notes))" in section
    unswept = FeasibilityReport(report.fits, (), report.comparison, (), None, VMAX, "none")
    (tmp_path / "unswept").mkdir()
    _, files = feasibility_section(tmp_path / "unswept", unswept, overwrite=False)
    assert sorted(p.name for p in files) == ["compare.csv", "feasibility.json", "which_corner.png"]


def test_the_output_layer_computes_no_feasibility() -> None:
    """loopkin.output imports no function of loopkin.feasibility (only the report's type, for annotations), and its
    feasibility and demo modules plan no path: the demo's computation lives in loopkin.demo_run."""
    import loopkin.output as output

    computing = {"fit", "place", "compare", "radius_sweep", "corner_plans", "strategy_metrics", "unit_motion"}
    folder = Path(output.__file__).parent
    for path in folder.glob("*.py"):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.ImportFrom) and (node.module or "").startswith("loopkin.feasibility"):
                assert not computing & {a.name for a in node.names}, (path.name, node.module)
    for name in ("feasibility.py", "demo.py"):
        for node in ast.walk(ast.parse((folder / name).read_text())):
            if isinstance(node, ast.ImportFrom):
                assert node.module not in ("loopkin.paths.polyline", "loopkin.trajectory", "loopkin.api"), name
