"""``compare --speed-law fastest``: each corner strategy under both speed laws (issue 24), in the CLI, its CSV and
over HTTP.

What is checked, and against what:

- the fastest law of every strategy on every paper arm is no slower than the paper's law at the strategy's own
  fastest feasible speed (``fit``'s cycle time: the paper's law is a feasible law of the same path, so the optimum
  cannot be slower; 1e-9 relative);
- each entry is ``fit --speed-law fastest`` of the same plan (``--corner``/``--transition`` of the strategy): cycle
  time within 1e-12 relative, the same binding limits and stretches;
- the paper's side of the table is ``compare``'s own fits, and the rows and fits of the document are those of plain
  ``compare`` (the fastest law only adds ``speed_law`` and ``fastest_law``); ``--speed-law paper`` prints what
  ``compare`` prints;
- the text stays within 100 columns; the CSV's added columns are the JSON's numbers;
- ``POST /compare`` with ``speed_law`` answers the CLI's JSON; ``corner_speed``: strategies without a loop corner
  skipped with why, none with one refused in one line naming the parameter (exit 2, HTTP 422); ``tool_speed_max``
  reaches every strategy;
- the demo's figure of both laws: its data against ``fit`` and the law's own ṡ, both laws and every binding
  stretch drawn, titles, labels and legends inside the figure; the section writes and links it.
"""

from __future__ import annotations

import contextlib
import io
import json
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from fastapi.testclient import TestClient

from cli_run import run as cli  # the in-process CLI runner beside the tests
from loopkin.cli import main
from loopkin.feasibility import STRATEGIES
from loopkin.paths.strategies import compare_variants
from loopkin.robots import ARM_NAMES
from loopkin.service import models
from loopkin.service.app import create_app

#: The optimum against a feasible law of the same path: never slower, up to round-off (relative).
NOT_SLOWER = 1e-9
#: compare's fastest law against fit's of the same plan (relative): the same computation.
SAME = 1e-12


@pytest.fixture(scope="module")
def client() -> Iterator[TestClient]:
    with TestClient(create_app(), base_url="http://127.0.0.1") as c:
        yield c


def _json(capsys: pytest.CaptureFixture[str], *argv: str) -> Any:
    code, out, err = cli(capsys, *argv)
    assert code == 0, err
    return json.loads(out)


@pytest.fixture(scope="module")
def both(tmp_path_factory: pytest.TempPathFactory) -> tuple[dict[str, Any], dict[str, Any], Path]:
    """``compare --json`` and ``compare --speed-law fastest --json --csv`` on the paper's corner and three arms (the
    CLI in-process, module-scoped: its standard output captured here rather than by ``capsys``)."""

    def run(*argv: str) -> dict[str, Any]:
        out = io.StringIO()
        with contextlib.redirect_stdout(out):
            assert main(list(argv)) == 0
        document: dict[str, Any] = json.loads(out.getvalue())
        return document

    csv = tmp_path_factory.mktemp("compare") / "compare.csv"
    return run("compare", "--json"), run("compare", "--speed-law", "fastest", "--json", "--csv", str(csv)), csv


def test_the_fastest_law_adds_and_changes_nothing(both: tuple[dict[str, Any], dict[str, Any], Path]) -> None:
    paper, fastest, _ = both
    assert "speed_law" not in paper and "fastest_law" not in paper  # the default document as before
    assert {k: v for k, v in fastest.items() if k not in ("speed_law", "fastest_law")} == paper
    assert fastest["speed_law"]["name"] == "fastest" and fastest["speed_law"]["corner_speed"] is None
    entries = fastest["fastest_law"]
    assert [(e["arm"], e["strategy"]) for e in entries] == [(a, s) for a in ARM_NAMES for s in STRATEGIES]
    fits = {(f["arm"], f["strategy"]): f for f in paper["fits"]}
    for e in entries:
        fit = fits[(e["arm"], e["strategy"])]
        assert e["paper_cycle_time"] == fit["cycle_time"] and e["skipped"] is None
        assert e["paper_binding"] == f"{fit['binding']['joint']} {fit['binding']['quantity']}"


def test_the_fastest_law_is_never_slower_than_the_papers(both: tuple[dict[str, Any], dict[str, Any], Path]) -> None:
    """On the paper's three arms every strategy has a feasible paper's law, and the optimum is at most its cycle
    (measured: 0.33 to 0.71 of it)."""
    _, fastest, _ = both
    for e in fastest["fastest_law"]:
        assert e["feasible"] and e["paper_cycle_time"] is not None, e
        assert e["cycle_time"] <= e["paper_cycle_time"] * (1 + NOT_SLOWER), (e["arm"], e["strategy"])
        assert e["ratio"] == pytest.approx(e["cycle_time"] / e["paper_cycle_time"], rel=1e-15)
        assert e["binding"], (e["arm"], e["strategy"])  # some limit binds the optimum


@pytest.mark.parametrize("strategy", STRATEGIES)
def test_each_entry_is_fit_fastest_of_the_same_plan(
    both: tuple[dict[str, Any], dict[str, Any], Path], capsys: pytest.CaptureFixture[str], strategy: str
) -> None:
    corner, variant = compare_variants()[strategy]
    fits = _json(
        capsys,
        "fit",
        "--arm",
        "all",
        "--speed-law",
        "fastest",
        "--corner",
        corner.name,
        "--transition",
        variant.transition,
        "--json",
    )
    entries = {e["arm"]: e for e in both[1]["fastest_law"] if e["strategy"] == strategy}
    assert [f["arm"] for f in fits] == list(entries) == list(ARM_NAMES)
    for f in fits:
        e = entries[f["arm"]]
        assert e["cycle_time"] == pytest.approx(f["cycle_time"], rel=SAME, abs=0)
        assert e["binding"] == f["binding"] and e["utilisation"] == f["utilisation"]
        assert e["speed_law"] == f["speed_law"] and e["dt"] == f["dt"]


def test_the_text_table_and_the_csv(
    both: tuple[dict[str, Any], dict[str, Any], Path], capsys: pytest.CaptureFixture[str]
) -> None:
    _, fastest, csv = both
    code, out, err = cli(capsys, "compare", "--arm", "scara", "--strategies", "loop,stop", "--speed-law", "fastest")
    assert code == 0, err
    lines = out.splitlines()
    assert max(len(line) for line in lines) <= 100
    header = next(i for i, line in enumerate(lines) if line.startswith("arm") and "fastest law binds" in line)
    entries = {(e["arm"], e["strategy"]): e for e in fastest["fastest_law"]}
    for line in lines[header + 1 : header + 3]:
        arm, strategy, paper, optimum, ratio, binds = line.split(maxsplit=5)
        e = entries[(arm, strategy)]
        assert float(paper) == pytest.approx(e["paper_cycle_time"], rel=1e-4)  # 5 significant digits
        assert float(optimum) == pytest.approx(e["cycle_time"], rel=1e-4)
        assert float(ratio) == pytest.approx(e["ratio"], abs=6e-4)  # 3 decimals
        short = {"velocity": "qd", "acceleration": "qdd", "effort": "tau"}
        groups = [group.split() for group in binds.split("; ")]  # "qd theta2; tau theta1 theta2"
        shown = {(quantity, joint) for quantity, *joints in groups for joint in joints}
        assert shown == {(short[b["quantity"]], b["joint"]) for b in e["binding"]}, binds
    rows = [line.split(",") for line in csv.read_text().splitlines()]
    head = rows[0]
    assert head[-3:] == ["fastest_law_cycle_time", "fastest_law_binding", "fastest_law_skipped"]
    for row in rows[1:]:
        cell = dict(zip(head, row, strict=True))
        e = entries[(cell["arm"], cell["strategy"])]
        assert float(cell["fastest_law_cycle_time"]) == pytest.approx(e["cycle_time"], rel=1e-14)  # 15 digits
        assert cell["fastest_law_binding"] == ";".join(f"{b['joint']} {b['quantity']}" for b in e["binding"])
        assert cell["fastest_law_skipped"] == ""
    assert len(rows) - 1 == 2 * len(entries)  # both speeds per strategy and arm, as without the law


def test_paper_prints_what_compare_prints(capsys: pytest.CaptureFixture[str]) -> None:
    argv = ("compare", "--arm", "cartesian", "--strategies", "stop", "--fit-samples", "200")
    code, plain, err = cli(capsys, *argv)
    assert code == 0, err
    code, paper, err = cli(capsys, *argv, "--speed-law", "paper")
    assert code == 0, err
    assert paper == plain and "fastest law binds" not in plain


def test_http_answers_the_clis_json(client: TestClient, capsys: pytest.CaptureFixture[str]) -> None:
    body = {"arm": "scara", "strategies": ["loop", "stop"], "fit_samples": 300, "speed_law": "fastest"}
    expected = _json(
        capsys,
        "compare",
        "--arm",
        "scara",
        "--strategies",
        "loop,stop",
        "--fit-samples",
        "300",
        "--speed-law",
        "fastest",
        "--json",
    )
    r = client.post("/compare", json=body)
    assert r.status_code == 200, r.text
    assert r.json() == expected  # the same numbers, bit for bit
    doc = models.CompareResponse.model_validate(r.json())  # the documented schema holds (extra fields forbidden)
    assert doc.fastest_law is not None and len(doc.fastest_law) == 2


def test_corner_speed_skips_the_strategies_without_a_loop_corner(
    client: TestClient, capsys: pytest.CaptureFixture[str]
) -> None:
    argv = [
        "--arm",
        "scara",
        "--strategies",
        "loop,stop",
        "--fit-samples",
        "300",
        "--speed-law",
        "fastest",
        "--corner-speed",
        "0.25",
        "--corner-hold",
        "0.02",
    ]
    doc = _json(capsys, "compare", *argv, "--json")
    loop, stop = doc["fastest_law"]
    assert loop["strategy"] == "loop" and loop["skipped"] is None
    assert loop["speed_law"]["corner_speed"] == 0.25 and loop["speed_law"]["corner_hold"] == 0.02
    fit = _json(
        capsys,
        "fit",
        "--arm",
        "scara",
        "--speed-law",
        "fastest",
        "--corner",
        "loop",
        "--corner-speed",
        "0.25",
        "--corner-hold",
        "0.02",
        "--json",
    )
    assert loop["cycle_time"] == pytest.approx(fit["cycle_time"], rel=SAME, abs=0)
    assert stop["strategy"] == "stop" and stop["cycle_time"] is None and "no loop corner" in stop["skipped"]
    code, out, err = cli(capsys, "compare", *argv)
    assert code == 0, err
    assert "scara / stop: fastest law skipped: no loop corner" in out
    body = {
        "arm": "scara",
        "strategies": ["loop", "stop"],
        "fit_samples": 300,
        "speed_law": "fastest",
        "corner_speed": 0.25,
        "corner_hold": 0.02,
    }
    r = client.post("/compare", json=body)
    assert r.status_code == 200 and r.json() == doc


def test_a_tool_speed_bound_reaches_every_strategy(capsys: pytest.CaptureFixture[str]) -> None:
    """``--tool-speed-max`` applies to a strategy without a loop corner too: the entry is ``fit``'s with the same
    bound (1e-12 relative), and slower than without it (the unbounded SCARA peaks at 2.3 m/s on the stop)."""
    argv = ["--arm", "scara", "--strategies", "stop", "--fit-samples", "200", "--speed-law", "fastest"]
    (bounded,) = _json(capsys, "compare", *argv, "--tool-speed-max", "1.0", "--json")["fastest_law"]
    (free,) = _json(capsys, "compare", *argv, "--json")["fastest_law"]
    fit = _json(
        capsys,
        "fit",
        "--arm",
        "scara",
        "--corner",
        "stop",
        "--speed-law",
        "fastest",
        "--tool-speed-max",
        "1.0",
        "--json",
    )
    assert bounded["cycle_time"] == pytest.approx(fit["cycle_time"], rel=SAME, abs=0)
    assert bounded["tool_speed_peak"] <= 1.0 * (1 + 1e-9) < free["tool_speed_peak"]
    assert bounded["cycle_time"] > free["cycle_time"] and bounded["speed_law"]["tool_speed_max"] == 1.0


@pytest.mark.parametrize(
    ("argv", "option"),
    [
        (["--strategies", "blend,stop", "--speed-law", "fastest", "--corner-speed", "0.25"], "--corner-speed"),
        (["--corner-speed", "0.25"], "--corner-speed"),  # the paper's law takes no corner speed
        (["--speed-law", "fastest", "--corner-speed", "5"], "--corner-speed"),  # above what the SCARA allows at M
        (["--speed-law", "fastest", "--corner-hold", "0.02"], "--corner-hold"),  # a hold without a speed
        (["--speed-law", "quickest"], "--speed-law"),
    ],
)
def test_bad_speed_law_input_is_one_line(
    capsys: pytest.CaptureFixture[str], tmp_path: Path, argv: list[str], option: str
) -> None:
    csv = tmp_path / "out.csv"
    code, out, err = cli(capsys, "compare", "--arm", "scara", "--fit-samples", "200", "--csv", str(csv), *argv)
    assert code == 2 and out == "" and err.count("\n") == 1, err
    assert option in err and "Traceback" not in err
    assert not csv.exists()


@pytest.mark.parametrize(
    ("body", "parameter"),
    [
        ({"strategies": ["blend", "stop"], "speed_law": "fastest", "corner_speed": 0.25}, "corner_speed"),
        ({"strategies": ["stop"], "corner_speed": 0.25}, "corner_speed"),
        ({"strategies": ["stop"], "speed_law": "quickest"}, "speed_law"),
    ],
)
def test_bad_speed_law_input_over_http_is_a_422(client: TestClient, body: dict[str, Any], parameter: str) -> None:
    r = client.post("/compare", json={"arm": "scara", "fit_samples": 200, **body})
    assert r.status_code == 422, r.text
    e = models.ErrorResponse.model_validate(r.json()).error
    assert e.parameter == parameter and "\n" not in e.message and e.message.startswith(f"{parameter}: ")


# The demo's figure of both laws (issue 24): computed by loopkin.demo_run.law_profiles, drawn by
# loopkin.output.feasibility_figures.fig_speed_laws, written and linked by feasibility_section.


@pytest.fixture(scope="module")
def profiles() -> tuple[Any, ...]:
    """Both laws along the paper's corner for the SCARA and the Cartesian arm, as the demo computes them."""
    from loopkin import api
    from loopkin.demo_run import DEMO_SAMPLES, law_profiles
    from loopkin.robots import load_arm

    request = api.SolveRequest(path=api.PlanRequest())
    arms = [load_arm("scara"), load_arm("cartesian")]
    fits = api.fit(request, fit_samples=DEMO_SAMPLES, arms=arms)
    return law_profiles(request, request.path.trajectory(), arms, fits)


def test_the_profiles_are_both_laws_of_the_path(profiles: tuple[Any, ...]) -> None:
    """Against independent computations: the fastest law's cycle and bindings are `fit --speed-law fastest`'s
    (1e-12 relative; equal), its distance runs from 0 to the path's length (1e-9 m) and its tool speed, |v| of the
    composed geometry, is the law's own ṡ (the path is by arc length; 1e-9 relative); the paper's curve peaks at
    the fitted v_max (1e-9 relative) and lasts `fit`'s cycle time."""
    from loopkin import api
    from loopkin.api.speed import FASTEST, SpeedRequest
    from loopkin.robots import load_arm

    request = api.SolveRequest(path=api.PlanRequest())
    plan = request.path.trajectory()
    for p in profiles:
        arm = load_arm(p.arm)
        (fastest,) = api.fit(api.SolveRequest(arm=p.arm, speed=SpeedRequest(speed_law="fastest")))
        assert p.cycle_time == pytest.approx(fastest.cycle_time, rel=SAME, abs=0)
        assert [dict(b) for b in p.binding] == list(fastest.binding)
        law = FASTEST.solve(plan, arm, SpeedRequest(speed_law="fastest"))
        at = law.sample(p.t)
        np.testing.assert_allclose(p.distance, at.s, rtol=0, atol=1e-12)
        np.testing.assert_allclose(p.speed, at.sd, rtol=1e-9, atol=1e-12)
        assert p.distance[0] == pytest.approx(0.0, abs=1e-12) and p.t[-1] == pytest.approx(p.cycle_time, rel=1e-15)
        assert p.distance[-1] == pytest.approx(plan.length, abs=1e-9)
        (paper,) = api.fit(api.SolveRequest(arm=p.arm), fit_samples=500)
        assert p.paper_v == paper.v_max and p.paper_cycle_time == paper.cycle_time
        assert p.paper_speed.max() == pytest.approx(paper.v_max, rel=1e-9)
        assert p.paper_distance[-1] == pytest.approx(plan.length, abs=1e-9)
        assert p.ratio == pytest.approx(p.cycle_time / p.paper_cycle_time, rel=1e-15) and p.ratio < 1.0


def test_the_figure_draws_both_laws_and_the_bindings(profiles: tuple[Any, ...]) -> None:
    from matplotlib.text import Text

    from loopkin.output.feasibility_figures import fig_speed_laws
    from loopkin.output.plots import DPI

    fig = fig_speed_laws(profiles)
    axes = fig.axes
    assert len(axes) == len(profiles)
    for ax, p in zip(axes, profiles, strict=True):
        lines = {line.get_label(): line for line in ax.lines}
        paper = next(line for label, line in lines.items() if label.startswith("paper's law at"))
        fastest = next(line for label, line in lines.items() if label.startswith("fastest law:"))
        np.testing.assert_array_equal(paper.get_xdata(), p.paper_distance * 1e3)
        np.testing.assert_array_equal(paper.get_ydata(), p.paper_speed)
        np.testing.assert_array_equal(fastest.get_xdata(), p.distance * 1e3)
        np.testing.assert_array_equal(fastest.get_ydata(), p.speed)
        assert f"{p.cycle_time:.4g} s" in fastest.get_label() and f"{p.paper_cycle_time:.4g} s" in paper.get_label()
        assert f"it binds: {p.paper_binding}" in lines
        lo, hi = ax.get_ylim()
        x0, x1 = ax.get_xlim()
        for line in (paper, fastest):  # every sample inside the axes
            y = np.asarray(line.get_ydata(), dtype=float)
            x = np.asarray(line.get_xdata(), dtype=float)
            assert lo <= y.min() and y.max() <= hi and x0 <= x.min() and x.max() <= x1
        bars = ax.collections
        assert len(bars) == len(p.binding) > 0  # one row of bars per binding limit, each labelled
        for collection, b in zip(bars, p.binding, strict=True):
            assert collection.get_label() == f"fastest law binds: {b['joint']} {b['quantity']}"
            spans = sorted(
                (float(path.vertices[:, 0].min()), float(path.vertices[:, 0].max())) for path in collection.get_paths()
            )
            expected = sorted((lo_ * 1e3, hi_ * 1e3) for lo_, hi_ in b["stretches"])
            np.testing.assert_allclose(spans, expected, rtol=0, atol=1e-9)  # [mm]
            # under the speed axis (y < 0), inside the axes
            assert all(
                lo <= path.vertices[:, 1].min() and path.vertices[:, 1].max() < 0 for path in collection.get_paths()
            )
    # every title, label and legend inside the figure, the titles apart (as the study figures' test)
    fig.set_dpi(DPI)
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    heading = [t for t in fig.findobj(Text) if t.get_text() and t.get_text() == fig.get_suptitle()]
    titles = heading[:1] + [ax.title for ax in axes]
    assert len(titles) == 1 + len(axes) and all(t.get_text() for t in titles)
    texts = [*titles, *(ax.yaxis.label for ax in axes), axes[-1].xaxis.label]
    boxes = [t.get_window_extent(renderer) for t in texts] + [
        ax.get_legend().get_window_extent(renderer) for ax in axes
    ]
    width, height = fig.bbox.width, fig.bbox.height
    for box in boxes:
        assert box.x0 >= 0 and box.y0 >= 0 and box.x1 <= width and box.y1 <= height, (box, width, height)
    title_boxes = boxes[: len(titles)]
    for i, a in enumerate(title_boxes):
        for b in title_boxes[i + 1 :]:
            assert a.x1 + 1 <= b.x0 or b.x1 + 1 <= a.x0 or a.y1 + 1 <= b.y0 or b.y1 + 1 <= a.y0, (a, b)


def test_the_demo_section_writes_and_links_the_figure(profiles: tuple[Any, ...], tmp_path: Path) -> None:
    from dataclasses import replace

    from loopkin.feasibility import compare, corner_plans
    from loopkin.feasibility.report import FeasibilityReport
    from loopkin.output.feasibility_figures import feasibility_section
    from loopkin.robots import load_arm

    points = [(0.5, 0.5, 1.0), (0.54, 0.53, 1.0), (0.54, 0.5, 1.0)]
    plans, _ = corner_plans(points, ("stop",), vmax=0.25, delta=0.02)
    comparison = compare(plans, [load_arm("scara")], np.array(points), common_speed=0.25, fit_samples=200)
    report = FeasibilityReport((), (), comparison, (), None, 0.25, "none", profiles)
    section, written = feasibility_section(tmp_path, report, overwrite=False)
    assert sorted(p.name for p in written) == [
        "compare.csv",
        "feasibility.json",
        "speed_laws.json",
        "speed_laws.png",
        "which_corner.png",
    ]
    assert (tmp_path / "speed_laws.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert json.loads((tmp_path / "speed_laws.json").read_text()) == json.loads(
        json.dumps([p.record() for p in profiles])
    )
    assert 'src="speed_laws.png"' in section and 'href="speed_laws.json"' in section
    assert "<h3>The paper's law against the fastest law</h3>" in section
    for p in profiles:
        assert f"<td>{p.arm}</td>" in section and f"<td>{p.cycle_time:.5g}</td>" in section
    (tmp_path / "none").mkdir()
    _, files = feasibility_section(tmp_path / "none", replace(report, laws=()), overwrite=False)
    assert "speed_laws.png" not in {p.name for p in files}  # nothing of the laws when none were computed
