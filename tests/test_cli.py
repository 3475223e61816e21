"""``loopkin plan``: the JSON and CSV contract, and one-line errors with exit status 2."""

import csv
import json

import numpy as np
import pytest

from cli_run import run, run_json, spawn  # the helpers beside the tests
from loopkin.output.records import PLAN_CSV_HEADER


def test_plan_json_has_the_contract_keys_and_values(capsys, paper_plan):
    code, out, err = run(capsys, "plan", "--json")
    assert code == 0 and err == ""
    doc = json.loads(out)
    assert set(doc) == {"geometry", "timing", "lengths"}
    assert set(doc["geometry"]) == {"B", "M", "E", "O1", "T1", "T2", "R", "delta", "beta", "beta_b"}
    assert set(doc["timing"]) == {"t_BM", "t_MT1", "t_A", "t_T2M", "t_ME", "p_BM", "p_ME", "tau", "t_e", "t_M1", "t_M2"}
    assert set(doc["lengths"]) == {"BM", "MT1", "arc", "T2M", "ME", "total"}
    assert doc["timing"]["t_e"] == paper_plan.timing.t_e and doc["geometry"]["O1"] == paper_plan.geometry.O1.tolist()


def test_plan_options_reach_the_planner(capsys):
    code, out, _ = run(
        capsys, "plan", "--json", "--B", "0,0,0", "--M", "1,0,0", "--E", "1,1,0", "--radius", "0.1", "--vmax", "2"
    )
    doc = json.loads(out)
    assert code == 0 and doc["geometry"]["R"] == pytest.approx(0.1, rel=1e-12)
    assert doc["geometry"]["delta"] == pytest.approx(0.1 * np.sqrt(2), rel=1e-12)
    assert doc["timing"]["t_MT1"] == pytest.approx(0.1 / 2, rel=1e-12)  # tangent length R at a right angle


def test_plan_csv_rows(tmp_path, capsys, paper_plan):
    path = tmp_path / "plan.csv"
    code, out, _ = run(capsys, "plan", "--csv", str(path), "--dt", "0.01")
    assert code == 0 and str(path) in out
    with path.open() as handle:
        rows = list(csv.reader(handle))
    assert rows[0] == PLAN_CSV_HEADER
    expected = paper_plan.sample_uniform(0.01)
    assert len(rows) - 1 == len(expected)
    assert [r[1] for r in rows[1:]] == expected.segment_names
    values = np.array([[float(x) for i, x in enumerate(r) if i != 1] for r in rows[1:]])
    np.testing.assert_allclose(values[:, 0], expected.t, rtol=1e-14)
    np.testing.assert_allclose(values[:, 1:4], expected.position, rtol=1e-14)  # written with 15 digits
    np.testing.assert_allclose(values[:, 10:13], expected.jerk, rtol=1e-14, atol=1e-9)


def test_existing_csv_is_not_overwritten_without_force(tmp_path, capsys):
    path = tmp_path / "mine.csv"
    path.write_text("my data\n")
    code, _, err = run(capsys, "plan", "--csv", str(path))
    assert code == 2 and path.read_text() == "my data\n"
    assert err.count("\n") == 1 and "csv" in err and "--force" in err
    code, _, _ = run(capsys, "plan", "--csv", str(path), "--force")
    assert code == 0 and path.read_text().startswith("t,segment")


@pytest.mark.parametrize(
    ("argv", "words"),
    [
        (["--B", "1,2"], "--B"),
        (["--M", "a,b,c"], "--M"),
        (["--E", "0.58,0.56,1"], "collinear"),
        (["--E", "0.54,0.53,1"], "coincide"),
        (["--delta", "-1"], "delta"),
        (["--radius", "0"], "radius"),
        (["--delta", "1", "--radius", "1"], "not allowed"),
        (["--vmax", "nan"], "vmax"),
        (["--vmax", "abc"], "--vmax"),
        (["--vmax", "1e-300"], "vmax"),  # t_BM⁹ overflows
        (["--vmax", "1e300"], "out of range"),
        (["--dt", "0"], "dt"),
        (["--dt", "1e-9"], "at most 10000000 samples"),
        (["--B", "1,1,inf"], "finite"),
        (["--csv", "/nonexistent-folder/x.csv"], "csv"),
    ],
)
def test_bad_input_is_one_line_and_status_2(argv, words, capsys):
    code, out, err = run(capsys, "plan", *argv)
    assert code == 2 and out == ""
    assert err.count("\n") == 1 and err.startswith("loopkin plan: error: ") and words in err, err


def test_console_script_gives_no_traceback(tmp_path):
    """The installed entry point, as a user runs it."""
    proc = spawn("plan", "--E", "0.58,0.56,1", cwd=tmp_path, timeout=60)
    assert proc.returncode == 2 and "Traceback" not in proc.stderr and proc.stderr.count("\n") == 1
    assert "collinear" in proc.stderr
    proc = spawn("plan", cwd=tmp_path, timeout=60)
    assert proc.returncode == 0 and "t_e 0.813681 s" in proc.stdout


def test_solve_json_for_one_arm(capsys):
    doc = run_json(capsys, "solve", "--arm", "scara", "--json")
    assert {"arm", "urdf", "tool_frame", "base", "joints", "branch", "checks", "peaks", "limits"} <= set(doc)
    assert doc["arm"] == "scara" and doc["joints"] == ["theta1", "theta2", "lambda3"]
    assert doc["urdf"].endswith("scara.urdf") and doc["tool_frame"] == "tool"
    base = np.array(doc["base"])
    assert base.shape == (4, 4) and np.allclose(base[3], [0, 0, 0, 1])
    assert all(c["passed"] and c["max_error"] <= c["tolerance"] for c in doc["checks"].values())
    assert doc["peaks"]["qd"]["theta1"]["abs_max"] <= doc["limits"]["velocity"]["theta1"]


def test_solve_json_for_all_arms_is_a_list(capsys):
    code, out, _ = run(capsys, "solve", "--json", "--dt", "0.005")
    docs = json.loads(out)
    assert code == 0 and [d["arm"] for d in docs] == ["anthropomorphic", "scara", "cartesian"]


def test_solve_csv(tmp_path, capsys, paper_plan):
    path = tmp_path / "rrr.csv"
    code, _, _ = run(capsys, "solve", "--arm", "anthropomorphic", "--csv", str(path), "--dt", "0.01")
    assert code == 0
    with path.open() as handle:
        rows = list(csv.reader(handle))
    joints = ["theta1", "theta2", "theta3"]
    assert rows[0] == ["t", "x", "y", "z"] + [f"{k}_{j}" for k in ("q", "qd", "qdd", "tau") for j in joints]
    values = np.array(rows[1:], dtype=float)
    np.testing.assert_allclose(values[:, 1:4], paper_plan.sample(values[:, 0]).position, atol=1e-12)  # FK, world [m]


@pytest.mark.parametrize(
    ("argv", "words", "status"),
    [
        (["--arm", "puma"], "--arm", 2),
        (["--arm", "scara", "--branch", "sideways"], "elbow_left, elbow_right", 2),
        (["--branch", "elbow_left"], "single --arm", 2),
        (["--csv", "x.csv"], "single --arm", 2),
        (["--arm", "anthropomorphic", "--B", "2,2,1"], "cannot reach sample 0", 1),  # infeasible, not bad input
        (["--arm", "scara", "--vmax", "5", "--dt", "0.0005"], "exceeds its limit", 1),
        (["--arm", "cartesian", "--E", "0.54,0.53,1"], "coincide", 2),
        (["--arm", "scara", "--base", "0,0,0"], "0.635 m outside its workspace", 1),
        (["--arm", "scara", "--base", "0,0"], "--base", 2),
        (["--base", "0,0,0.7"], "single --arm", 2),
        (["--arm", "anthropomorphic", "--radius", "1e-9"], "fewer than 4 samples", 2),  # loop between samples
    ],
)
def test_solve_bad_input_is_one_line(argv, words, status, capsys):
    code, out, err = run(capsys, "solve", *argv)
    assert code == status and out == ""
    assert err.count("\n") == 1 and err.startswith("loopkin solve: error: ") and words in err, err


def test_solve_base_option_places_the_arm(capsys):
    code, out, err = run(capsys, "solve", "--arm", "anthropomorphic", "--base", "0.1,0.12,0.67,0.7", "--json")
    assert code == 0, err
    base = np.array(json.loads(out)["base"])
    c, s = np.cos(0.7), np.sin(0.7)
    np.testing.assert_allclose(base, [[c, -s, 0, 0.1], [s, c, 0, 0.12], [0, 0, 1, 0.67], [0, 0, 0, 1]], atol=1e-15)


def test_replay_html_writes_a_self_contained_page_and_keeps_an_existing_one(tmp_path, capsys):
    path = tmp_path / "replay.html"
    code, out, err = run(capsys, "replay", "--arm", "cartesian", "--html", str(path), "--dt", "0.01")
    assert code == 0 and str(path) in out, err
    page = path.read_text()
    assert "<script" in page and "http://" not in page.replace("http://www.w3.org", "")
    code, _, err = run(capsys, "replay", "--arm", "cartesian", "--html", str(path))
    assert code == 2 and "--force" in err and err.count("\n") == 1
    code, _, err = run(capsys, "replay", "--slowdown", "0", "--html", str(tmp_path / "x.html"))
    assert code == 2 and "--slowdown" in err and err.count("\n") == 1


def test_fit_json_keys_and_exit_status(capsys):
    """``loopkin fit --json``: the keys other tools read; the SCARA binds on θ1's effort (the issue's 0.7 passes,
    0.8 fails)."""
    code, out, err = run(capsys, "fit", "--arm", "scara", "--json", "--samples", "300")
    assert code == 0 and err == ""
    doc = json.loads(out)
    assert {"v_max", "cycle_time", "binding", "utilisation", "arm", "base"} <= set(doc)
    assert (doc["binding"]["joint"], doc["binding"]["quantity"]) == ("theta1", "effort")
    assert 0.7 < doc["v_max"] < 0.8 and doc["base"]["option"] == "0.05,0.05,0.785,0.785398"


def test_fit_with_a_jerk_limit_reports_the_impulse_and_exits_1(tmp_path, capsys):
    path = tmp_path / "jerk.toml"
    path.write_text("[joints.theta1]\njerk = 500.0\n")
    code, out, err = run(capsys, "fit", "--arm", "scara", "--limits", str(path), "--samples", "200")
    assert code == 1 and "infeasible" in out and "impulse" in out
    code, out, err = run(capsys, "fit", "--limits", str(path))
    assert code == 2 and "limits" in err and len(err.strip().splitlines()) == 1
    code, out, err = run(capsys, "solve", "--arm", "scara", "--limits", str(path), "--dt", "0.002")
    # solve reads the same file; an infeasible motion exits 1 (issue 8's exit-code rule)
    assert code == 1 and "theta1 acceleration jumps" in err and "impulse in jerk" in err


@pytest.mark.parametrize(
    ("argv", "words"),
    [
        (["place", "--seed", "-1"], "--seed: got -1; expected a whole number from 0 to 4294967295"),  # was a traceback
        (["place", "--seed", str(2**32)], "--seed: got 4294967296"),
        (["place", "--reach", "-0.1"], "--reach"),
        (["place", "--maxiter", "0"], "--maxiter"),
        (["compare", "--strategies", "loop", "--radii", "0.01", "--corner", "blend"], "--corner"),
        (["compare", "--strategies", "blend,stop", "--radii", "0.01"], "--radii: the radius sweep varies the loop"),
        (["compare", "--strategies", "stop", "--radius-figure", "r.png"], "--radius-figure: the radius sweep"),
    ],
)
def test_place_and_compare_bad_input_is_one_line_and_status_2(argv, words, capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    code, out, err = run(capsys, *argv, "--arm", "cartesian")
    assert code == 2 and out == "" and not list(tmp_path.iterdir())  # nothing written
    assert err.count("\n") == 1 and err.startswith(f"loopkin {argv[0]}: error: ") and words in err, err


def test_place_and_compare_from_the_command_line(tmp_path, capsys):
    """place reports the chosen --base (JSON ``base``); compare writes its CSV and both figures, and refuses to
    overwrite them without --force."""
    code, out, err = run(
        capsys, "place", "--arm", "cartesian", "--json", "--maxiter", "2", "--popsize", "3", "--reach", "0"
    )  # yaw only: a quick one-dimensional search
    doc = json.loads(out)
    assert code == 0 and doc["base"] == doc["best"][0]["option"] and doc["best"][0]["score"] >= doc["default"]["score"]
    files = [tmp_path / "c.csv", tmp_path / "c.png", tmp_path / "r.png"]
    argv = [
        "compare",
        "--arm",
        "cartesian",
        "--samples",
        "200",
        "--strategies",
        "loop,stop",
        "--radii",
        "0.005,0.01",
        "--csv",
        str(files[0]),
        "--figure",
        str(files[1]),
        "--radius-figure",
        str(files[2]),
    ]
    code, out, err = run(capsys, *argv)
    assert code == 0 and all(f.stat().st_size > 0 for f in files) and "impulse in jerk" in out
    rows = list(csv.DictReader(files[0].open()))
    assert [(r["strategy"], r["speed"]) for r in rows] == [
        ("loop", "fastest"),
        ("stop", "fastest"),
        ("loop", "common"),
        ("stop", "common"),
    ]
    code, out, err = run(capsys, "compare", "--corner", "blend")
    assert code == 2 and "--strategies" in err
    code, out, err = run(capsys, *argv)
    assert code == 2 and "already exists" in err
