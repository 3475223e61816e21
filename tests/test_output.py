"""Figures, atomic files and the demo folder."""

import json

import numpy as np
import pytest
from matplotlib.figure import Figure

from cli_run import run, run_ok, run_redirected
from loopkin import OutputExists, plan_loop
from loopkin.output import plots
from loopkin.output.demo import MARKER, mark_folder, prepare_folder
from loopkin.output.files import atomic_write, atomic_write_text
from paper_corner import CORNER, DELTA, VMAX

PNG = b"\x89PNG\r\n\x1a\n"


def test_atomic_write_keeps_the_old_file_when_writing_fails(tmp_path):
    path = tmp_path / "out.csv"
    path.write_text("old\n")

    def explode(handle):
        handle.write("half a row")
        raise RuntimeError("disk full")

    with pytest.raises(RuntimeError):
        atomic_write(path, explode, parameter="csv", overwrite=True)
    assert path.read_text() == "old\n" and sorted(p.name for p in tmp_path.iterdir()) == ["out.csv"]
    with pytest.raises(OutputExists, match="already exists"):
        atomic_write_text(path, "new\n", parameter="csv")
    atomic_write_text(path, "new\n", parameter="csv", overwrite=True)
    assert path.read_text() == "new\n"


def test_atomic_write_never_replaces_a_file_that_appears_meanwhile(tmp_path):
    path = tmp_path / "out.csv"

    def racing(handle):
        path.write_text("theirs\n")  # another program creates the file while we write ours
        handle.write("ours\n")

    with pytest.raises(OutputExists):
        atomic_write(path, racing, parameter="csv")
    assert path.read_text() == "theirs\n" and sorted(p.name for p in tmp_path.iterdir()) == ["out.csv"]


def test_figures_have_labelled_axes_and_mark_the_loop(tmp_path):
    plan = plan_loop(*CORNER, vmax=VMAX, delta=DELTA)
    samples = plan.sample_uniform(0.002)
    figures = plots.plan_figures(plan, samples)
    assert set(figures) == {
        "fig04_path",
        "fig05_positions",
        "fig06_velocities",
        "fig07_accelerations",
        "tool_jerk",
        "fig07_accelerations_clothoid",
    }
    for name, fig in figures.items():
        assert isinstance(fig, Figure)
        for ax in fig.axes:
            assert ax.get_xlabel() and ax.get_ylabel(), name
            assert "[" in ax.get_ylabel() or name == "fig04_path"  # units in brackets
        if name != "fig04_path":
            spans = [p for ax in fig.axes for p in ax.patches]  # the shaded loop period
            assert spans, name
    fig = figures["fig07_accelerations"]
    labels = [line.get_label() for line in fig.axes[0].lines]
    assert {"$a_x$", "$a_y$", "$|a|$"} <= set(labels) and "$a_z$" not in labels  # horizontal corner: no z
    tilted = plan_loop((0, 0, 0), (0.1, 0, 0.05), (0.1, 0.1, 0.1), vmax=0.2, radius=0.01)
    labels = [line.get_label() for line in plots.fig_accelerations(tilted, tilted.sample_uniform(0.005)).axes[0].lines]
    assert "$a_z$" in labels
    path = plots.save_figure(fig, tmp_path / "a.png")
    assert path.read_bytes()[:8] == PNG


def test_fig7_companion_has_no_acceleration_jump():
    """The clothoid companion of Fig. 7: same corner and R, and its plotted |a| has no step (the paper's has two)."""
    plan = plan_loop(*CORNER, vmax=VMAX, delta=DELTA)
    companion = plots.clothoid_companion(plan)
    assert companion.acceleration_jumps.size == 0 and plan.acceleration_jumps.size == 2
    assert companion.corners[0].geometry["R"] == plan.geometry.R
    fig = plots.fig_accelerations_clothoid(plan, 1e-4)
    magnitude = next(line for line in fig.axes[0].lines if line.get_label() == "$|a|$").get_ydata()
    step = np.abs(np.diff(magnitude)).max()
    paper = np.abs(np.diff(np.linalg.norm(plan.sample_uniform(1e-4).acceleration, axis=1))).max()
    # With dt = 1e-4 s the companion's |a| changes by at most jerk·dt (≈ 0.2 m/s² here); the paper's jumps by v²/R.
    assert step < 0.05 * plan.v_max**2 / plan.geometry.R < paper


def test_prepare_folder_refuses_a_users_folder(tmp_path):
    mine = tmp_path / "mine"
    mine.mkdir()
    (mine / "thesis.tex").write_text("precious")
    with pytest.raises(OutputExists, match="already exists"):
        prepare_folder(mine, force=False)
    prepare_folder(mine, force=True)
    assert (mine / "thesis.tex").read_text() == "precious"
    assert not (mine / MARKER).exists()  # claimed only once a demo has been written (mark_folder)
    fresh = tmp_path / "new" / "deeper"
    prepare_folder(fresh, force=False)
    (fresh / "plan.json").write_text("{}")
    mark_folder(fresh)
    prepare_folder(fresh, force=False)  # ours now: a rerun is fine
    (tmp_path / "file").write_text("x")
    with pytest.raises(Exception, match="is a file"):
        prepare_folder(tmp_path / "file", force=True)


@pytest.fixture(scope="module")
def demo(tmp_path_factory):
    out = tmp_path_factory.mktemp("demo") / "loopkin-demo"
    code, _, err = run_redirected("demo", "--out", str(out))
    assert code == 0, err
    return out


def test_demo_writes_everything(demo):
    names = {p.name for p in demo.iterdir()}
    arms = ("anthropomorphic", "scara", "cartesian")
    expected = {"plan.json", "solve.json", "plan.csv", "replay.html", "index.html", MARKER}
    expected |= {f"{a}.csv" for a in arms} | {f"{a}_{q}.png" for a in arms for q in ("q", "qd", "qdd", "tau")}
    expected |= {
        "fig04_path.png",
        "fig05_positions.png",
        "fig06_velocities.png",
        "fig07_accelerations.png",
        "tool_jerk.png",
        "fig07_accelerations_clothoid.png",
    }
    assert expected <= names
    assert not [n for n in names if n.endswith(".tmp")]
    solve = json.loads((demo / "solve.json").read_text())
    assert [d["arm"] for d in solve] == list(arms) and all(d["passed"] for d in solve)
    index = (demo / "index.html").read_text()
    # 18 figures of the solve (with Fig. 7's clothoid companion), 1 of the tracking study's small instance, and
    # the three of the "how fast / which corner" section (issue 12; issue 24's speed laws)
    assert 'href="replay.html"' in index and index.count("<img") == 18 + 1 + 3 and "numerical_ik_warm" in index
    assert 'src="speed_laws.png"' in index and 'href="speed_laws.json"' in index
    for png in demo.glob("*.png"):
        assert png.read_bytes()[:8] == PNG


def test_demo_links_a_small_tracking_study(demo):
    """``loopkin demo`` runs a small instance of ``loopkin study tracking`` (in-process) and links it."""
    index = (demo / "index.html").read_text()
    assert 'href="study/summary.md"' in index and 'src="study/error_vs_radius_anthropomorphic.png"' in index
    rows = (demo / "study" / "table.csv").read_text().splitlines()
    assert len(rows) == 1 + 6 and all(",ok," in row for row in rows[1:])  # 3 radii × 2 stiffnesses, all simulated
    assert "Smallest loop radius" in (demo / "study" / "summary.md").read_text()


def test_demo_has_the_how_fast_which_corner_section(demo):
    """feasibility.json's fits are loopkin.feasibility.fit's (same samples), compare.csv has every strategy on every
    arm at both speeds, and the page shows the section with its two figures."""
    from loopkin.demo_run import DEMO_SAMPLES
    from loopkin.feasibility import STRATEGIES, fit
    from loopkin.robots import load_arm

    doc = json.loads((demo / "feasibility.json").read_text())
    plan = plan_loop(*CORNER, vmax=VMAX, delta=DELTA)
    scara = next(f for f in doc["fit"] if f["arm"] == "scara")
    assert scara["v_max"] == fit(plan, load_arm("scara"), fit_samples=DEMO_SAMPLES).v_max
    assert {p["arm"] for p in doc["place"]} == {"anthropomorphic", "scara", "cartesian"}
    rows = (demo / "compare.csv").read_text().splitlines()
    assert len(rows) - 1 == 3 * len(STRATEGIES) * 2
    index = (demo / "index.html").read_text()
    assert "How fast / which corner" in index and 'src="which_corner.png"' in index and 'src="loop_size.png"' in index


def test_demo_reruns_into_its_own_folder_but_not_into_a_users(demo, tmp_path, capsys):
    run_ok(capsys, "demo", "--out", str(demo))
    mine = tmp_path / "mine"
    mine.mkdir()
    (mine / "notes.txt").write_text("mine")
    code, _, err = run(capsys, "demo", "--out", str(mine))
    assert code == 2, err
    assert err.count("\n") == 1 and "--force" in err and (mine / "notes.txt").read_text() == "mine"
    assert sorted(p.name for p in mine.iterdir()) == ["notes.txt"]


def test_demo_csv_matches_solve_json(demo):
    rows = np.loadtxt(demo / "scara.csv", delimiter=",", skiprows=1)
    doc = next(d for d in json.loads((demo / "solve.json").read_text()) if d["arm"] == "scara")
    header = (demo / "scara.csv").read_text().splitlines()[0].split(",")
    col = header.index("qd_theta1")
    assert np.abs(rows[:, col]).max() == pytest.approx(doc["peaks"]["qd"]["theta1"]["abs_max"], rel=1e-14)


def test_joint_figures_mark_t1_t2_and_draw_the_limits():
    """T1/T2 (where q̈ jumps) are dotted and labelled on every joint plot; finite limits are red dashed lines at
    exactly ±limit [same unit as the curve]."""
    from loopkin.robots import load_arm

    plan = plan_loop(*CORNER, vmax=VMAX, delta=DELTA)
    samples = plan.sample_uniform(0.002)
    arm = load_arm("scara")
    qd = np.zeros((len(samples), 3))
    low, high = arm.limits.bounds("velocity")
    fig = plots.fig_joints(plan, "scara", samples.t, qd, arm.joint_names, [False, False, True], "qd", (low, high))
    t1, t2 = plan.acceleration_jumps
    for j, ax in enumerate(fig.axes):
        texts = {t.get_text() for t in ax.texts}
        assert {"$T_1$", "$T_2$"} <= texts
        vertical = {round(float(line.get_xdata()[0]), 12) for line in ax.lines if line.get_linestyle() == ":"}
        assert vertical == {round(float(t1), 12), round(float(t2), 12)}
        red = sorted(float(line.get_ydata()[0]) for line in ax.lines if line.get_label() == "limit")
        assert red == [float(low[j]), float(high[j])]
    bare = plots.fig_joints(plan, "scara", samples.t, qd, arm.joint_names, [False, False, True], "q")
    assert not [line for ax in bare.axes for line in ax.lines if line.get_label() == "limit"]


def test_vector_figures_name_the_quantity_and_fig4_has_an_equal_box():
    plan = plan_loop(*CORNER, vmax=VMAX, delta=DELTA)
    samples = plan.sample_uniform(0.002)
    assert plots.fig_velocities(plan, samples).axes[0].get_ylabel() == "velocity [m/s]"
    assert plots.fig_accelerations(plan, samples).axes[0].get_ylabel() == "acceleration [m/s²]"
    ax = plots.fig_path(plan, samples).axes[0]
    box = np.asarray(ax.get_box_aspect(), dtype=float)
    np.testing.assert_allclose(box / box[0], [1.0, 1.0, 1.0], rtol=0, atol=1e-12)  # matplotlib scales the box
    spans = [np.ptp(limits) for limits in (ax.get_xlim(), ax.get_ylim(), ax.get_zlim())]
    np.testing.assert_allclose(spans, spans[0], rtol=1e-12)  # equal data ranges in an equal box


def test_index_captions_say_what_each_figure_is_and_checks_are_explained(demo):
    import re

    page = (demo / "index.html").read_text()
    captions = re.findall(r"<figcaption>(.*?)</figcaption>", page)
    stems = sorted(p.stem for p in demo.glob("*.png"))
    assert len(captions) == len(stems) and not set(captions) & set(stems)  # sentences, not file names
    assert any("Fig. 4" in c for c in captions) and any("scara: joint velocities" in c for c in captions)
    assert "<th>what it checks</th>" in page and "central differences" in page


#: A script run after the page loads: the document's scroll width, the window's inner width, and every element whose
#: content is wider than its box without being a scroll container of its own (text cut off or pushed out), written
#: into the DOM for ``--dump-dom``.
_MEASURE = """<script>
window.addEventListener("load", function () {
  var cut = [];
  document.querySelectorAll("body *").forEach(function (e) {
    var scrolls = ["auto", "scroll"].indexOf(getComputedStyle(e).overflowX) >= 0;
    if (!scrolls && e.clientWidth > 0 && e.scrollWidth > e.clientWidth + 1) {
      cut.push(e.tagName + " " + e.scrollWidth + ">" + e.clientWidth + " " + e.textContent.slice(0, 40));
    }
  });
  var out = document.createElement("pre");
  out.id = "loopkin-measure";
  out.textContent = JSON.stringify({scroll: document.documentElement.scrollWidth, inner: window.innerWidth,
                                    cut: cut});
  document.body.appendChild(out);
});
</script>"""


@pytest.mark.browser
def test_demo_page_has_no_horizontal_overflow_at_1280_px(demo) -> None:  # type: ignore[no-untyped-def]
    """index.html in headless Chromium, 1280 × 800 px: the document is no wider than the window and no element's
    text runs past its box (tables may scroll inside their own box)."""
    import re
    import shutil
    import subprocess
    import sys
    import tempfile
    from pathlib import Path

    sys.path.insert(0, str(Path(__file__).parent))
    import browser

    chromium = browser.require_chromium()
    page = demo / "measure-index.html"  # beside index.html: its images load the same
    page.write_text((demo / "index.html").read_text(encoding="utf-8").replace("</body>", _MEASURE + "</body>"))
    work = Path(tempfile.mkdtemp(prefix="loopkin-chromium-"))
    try:
        done = subprocess.run(
            [
                chromium,
                *browser.CHROMIUM_FLAGS,
                f"--user-data-dir={work}",
                "--window-size=1280,800",
                "--virtual-time-budget=3000",
                "--dump-dom",
                page.resolve().as_uri(),
            ],
            capture_output=True,
            text=True,
            timeout=90,
            start_new_session=True,
        )
    finally:
        shutil.rmtree(work, ignore_errors=True)
        page.unlink()
    found = re.search(r'id="loopkin-measure">([^<]*)<', done.stdout)
    assert found is not None, done.stderr[-2000:]
    import html as html_module

    measured = json.loads(html_module.unescape(found[1]))
    assert measured["inner"] == 1280, measured
    assert measured["scroll"] <= measured["inner"] and measured["cut"] == [], measured
