"""``--speed-law fastest`` reaches ``export``, ``replay`` and ``plan`` (CLI, HTTP, Python), and ``solve`` times
every plan through one path (issue 24).

What is checked, and against what:

- export: the controller-rate CSV's q, q̇, q̈ at its times equal the planning solve of the same law at 0.1 ms at the
  same times (a second solve on another sampling; 1e-9 rad, 1e-7 rad/s, 1e-5 rad/s²), it ends at the law's
  duration, and its peaks hold the limits (1e-9 relative); the URScript streams ceil(T / 2 ms) targets, each the
  planning solve's q at k · 2 ms (1e-9 rad) and the last the rest pose at T; the rosbag's JointTrajectory ends at the
  law's duration (1 ns) and holds the planning solve itself; HTTP POST /export answers the CLI's bytes;
- replay: one clock, the longest arm's; every arm's q is its own solve's, held at rest after its end;
- plan: the fastest plan of an arm is the tool motion ``solve`` follows (FK of solve's q, 1e-9 m), its JSON's
  ``speed_law`` is solve's; without an arm one line naming ``--arm``, exit 2 (HTTP 422, parameter ``arm``);
- the paper's law (the default) gives the same bytes with and without ``--speed-law paper``, no ``speed_law`` key;
- check_resolution applies to the retimed plan: a segment the law passes in 40 µs is refused at 0.1 ms and solved
  at 10 µs (the old code solved it with no sample inside the segment); the segment times it uses equal the law's own
  piece index sampled every 0.1 µs (to 0.2 µs).
"""

from __future__ import annotations

import csv
import json
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from fastapi.testclient import TestClient

from cli_run import run as cli  # the in-process CLI runner beside the tests
from loopkin import api
from loopkin.api.speed import FASTEST, segment_times
from loopkin.crosschecks import tool_positions
from loopkin.errors import InvalidInput
from loopkin.pipeline import ArmSolution

FASTEST_LAW = api.SpeedRequest(speed_law="fastest")
#: Relative slack of a limit (the law holds every limit strictly).
LIMIT_SLACK = 1e-9


@pytest.fixture(scope="module")
def ur5_fastest() -> ArmSolution:
    """The UR5 solved under the fastest law at its own period (0.1 ms), every check run."""
    result = api.solve(api.SolveRequest(arm="ur5", speed=FASTEST_LAW))
    (solution,) = result.solutions
    assert solution.passed
    return solution


@pytest.fixture(scope="module")
def client() -> Any:
    from loopkin.service.app import create_app

    with TestClient(create_app(), base_url="http://127.0.0.1") as c:
        yield c


def _at(solution: ArmSolution, t: np.ndarray) -> np.ndarray:
    """Indices of the samples of ``solution`` at times ``t`` (each within 1e-12 s of one: the grids nest)."""
    index = np.searchsorted(solution.motion.t, t - 1e-12)
    assert np.abs(solution.motion.t[index] - t).max() <= 1e-12
    return np.asarray(index)


def _read_csv(path: Path) -> tuple[list[str], np.ndarray]:
    """The header and the numbers of a CSV (a plan's ``segment`` column of names left out)."""
    rows = list(csv.reader(path.read_text().splitlines()))
    keep = [k for k, name in enumerate(rows[0]) if name != "segment"]
    return [rows[0][k] for k in keep], np.array([[row[k] for k in keep] for row in rows[1:]], dtype=float)


def test_export_csv_at_the_rate_is_the_fastest_law_sampled_there(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], ur5_fastest: ArmSolution
) -> None:
    out = tmp_path / "ur5.csv"
    code, text, err = cli(
        capsys,
        "export",
        "--arm",
        "ur5",
        "--format",
        "csv",
        "--rate",
        "1000",
        "--out",
        str(out),
        "--speed-law",
        "fastest",
    )
    assert code == 0, err
    duration = float(ur5_fastest.motion.t[-1])
    assert f"speed law fastest: cycle time {duration:.6g} s, solved and checked every 0.0001 s" in text
    header, table = _read_csv(out)
    t = table[:, 0]
    # the law's duration (the CSV's %.15g: to 1e-14 s), every 1 ms before it
    assert abs(t[-1] - duration) <= 1e-14 and np.allclose(np.diff(t)[:-1], 1e-3, rtol=0, atol=1e-12)
    joints = ur5_fastest.arm.joint_names
    index = _at(ur5_fastest, t)
    m = ur5_fastest.motion
    for name, values, atol in (("q", m.q, 1e-9), ("qd", m.qd, 1e-7), ("qdd", m.qdd, 1e-5)):
        columns = [header.index(f"{name}_{joint}") for joint in joints]
        np.testing.assert_allclose(table[:, columns], values[index], rtol=0, atol=atol, err_msg=name)
    limits = ur5_fastest.arm.limits
    for name, quantity in (("qd", "velocity"), ("tau", "effort")):
        bound = limits.bounds(quantity)[1]
        columns = [header.index(f"{name}_{joint}") for joint in joints]
        finite = np.isfinite(bound)
        assert np.all(np.abs(table[:, columns])[:, finite] <= bound[finite] * (1 + LIMIT_SLACK)), name


def test_export_urscript_streams_the_fastest_law(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], ur5_fastest: ArmSolution
) -> None:
    from test_export import parse_urscript

    out = tmp_path / "ur5.script"
    code, _, err = cli(
        capsys, "export", "--arm", "ur5", "--format", "urscript", "--out", str(out), "--speed-law", "fastest"
    )
    assert code == 0, err
    servoj = [c for c in parse_urscript(out.read_text()) if c[0] == "servoj"]
    duration = float(ur5_fastest.motion.t[-1])
    period = 0.002
    assert len(servoj) == int(np.ceil(duration / period - 1e-9))  # the program lasts the law's duration (< 2 ms more)
    assert 0.0 <= len(servoj) * period - duration < period
    assert all(c[2]["t"] == period for c in servoj)
    targets = np.array([c[1] for c in servoj])
    t = np.append(np.arange(1, len(servoj)) * period, duration)
    np.testing.assert_allclose(targets, ur5_fastest.motion.q[_at(ur5_fastest, t)], rtol=0, atol=1e-9)


def test_export_rosbag_ends_at_the_laws_duration(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], ur5_fastest: ArmSolution
) -> None:
    from test_export import TOPIC_TRAJECTORY, ns, read_bag

    out = tmp_path / "bag"
    code, _, err = cli(
        capsys, "export", "--arm", "ur5", "--format", "rosbag", "--out", str(out), "--speed-law", "fastest"
    )
    assert code == 0, err
    _, messages, _ = read_bag(out)
    [(_, trajectory)] = messages[TOPIC_TRAJECTORY]
    points = trajectory.points
    m = ur5_fastest.motion
    assert len(points) == len(m)
    assert abs(ns(points[-1].time_from_start) - m.t[-1] * 1e9) <= 1.0  # the law's duration, to 1 ns
    np.testing.assert_allclose(np.array([p.positions for p in points]), m.q, rtol=0, atol=1e-12)


def test_http_export_is_the_cli_file(client: Any, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "ur5.csv"
    code, _, err = cli(
        capsys,
        "export",
        "--arm",
        "ur5",
        "--format",
        "csv",
        "--rate",
        "500",
        "--out",
        str(out),
        "--speed-law",
        "fastest",
        "--corner-speed",
        "0.2",
    )
    assert code == 0, err
    body = {"arm": "ur5", "format": "csv", "rate": 500.0, "speed_law": "fastest", "corner_speed": 0.2}
    answer = client.post("/export", json=body)
    assert answer.status_code == 200, answer.text
    assert answer.content == out.read_bytes()
    answer = client.post("/export", json={"arm": "ur5", "format": "urscript", "corner_speed": 0.2})
    assert answer.status_code == 422 and answer.json()["error"]["parameter"] == "corner_speed"


def test_export_refuses_bad_speed_options_in_cli_words(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "ur5.csv"
    code, text, err = cli(
        capsys, "export", "--arm", "ur5", "--format", "csv", "--rate", "500", "--out", str(out), "--corner-speed", "0.2"
    )
    assert code == 2 and text == "" and err.count("\n") == 1
    assert (
        "--corner-speed: the paper's law moves at vmax everywhere; expected --corner-speed with --speed-law "
        "fastest" in err
    ), err
    assert not out.exists()


def test_replay_of_every_arm_runs_one_clock(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    from loopkin.api.solve import replay_motion

    result = api.solve(api.SolveRequest(speed=FASTEST_LAW, validate=False))
    arms, t = replay_motion(result)
    durations = [float(s.motion.t[-1]) for s in result.solutions]
    assert len(set(durations)) == 3 and t[-1] == max(durations)
    for arm, solution in zip(arms, result.solutions, strict=True):
        q, n = solution.motion.q, len(solution.motion)
        assert arm.q.shape == (t.size, q.shape[1])
        np.testing.assert_array_equal(arm.q[: n - 1], q[: n - 1])  # its own motion, on its own clock
        np.testing.assert_array_equal(arm.q[n - 1 :], np.repeat(q[-1:], t.size - n + 1, axis=0))  # then at rest
        np.testing.assert_array_equal(t[: n - 1], solution.motion.t[: n - 1])  # the clocks nest
    page = tmp_path / "replay.html"
    code, _, err = cli(capsys, "replay", "--html", str(page), "--arm", "scara", "--speed-law", "fastest")
    assert code == 0 and page.stat().st_size > 0, err
    paper = api.solve(api.SolveRequest(arm="scara", validate=False))
    paper_arms, paper_t = replay_motion(paper)
    assert paper_t is paper.samples.t and paper_arms[0].q is paper.solutions[0].motion.q  # the paper's: as before


def test_http_replay_takes_the_speed_law(client: Any) -> None:
    answer = client.post("/replay", json={"arm": "scara", "speed_law": "fastest"})
    assert answer.status_code == 200 and answer.text.startswith("<!DOCTYPE html>"), answer.text[:200]
    answer = client.post("/replay", json={"arm": "scara", "tool_speed_max": 1.0})
    assert answer.status_code == 422 and answer.json()["error"]["parameter"] == "tool_speed_max"


def test_plan_of_an_arm_is_the_motion_solve_follows(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    out = tmp_path / "plan.csv"
    code, text, err = cli(capsys, "plan", "--speed-law", "fastest", "--arm", "scara", "--json", "--csv", str(out))
    assert code == 0, err
    record = json.loads(text)
    solved = api.solve(api.SolveRequest(arm="scara", speed=FASTEST_LAW))
    assert record["speed_law"] == solved.records()[0]["speed_law"]  # one law, the same record
    paper = json.loads(cli(capsys, "plan", "--json")[1])
    assert {k: v for k, v in record.items() if k != "speed_law"} == paper  # geometry as planned
    header, table = _read_csv(out)
    (solution,) = solved.solutions
    arm = solution.arm
    # the law's period, to its duration (the CSV's %.15g: to 1e-14 s)
    np.testing.assert_allclose(table[:, 0], solution.motion.t, rtol=0, atol=1e-14)
    position = table[:, [header.index(c) for c in ("x", "y", "z")]]
    fk = arm.to_world(tool_positions(arm.model, arm.model.createData(), arm.tool_frame_id, solution.motion.q))
    np.testing.assert_allclose(position, fk, rtol=0, atol=1e-9)  # the solved tool is where the plan says
    velocity = table[:, [header.index(c) for c in ("vx", "vy", "vz")]]
    assert np.linalg.norm(velocity, axis=1).max() > 0.6  # faster than the paper's 0.25 m/s (measured ~0.9)
    code, text, err = cli(capsys, "plan", "--speed-law", "fastest", "--arm", "scara")
    assert code == 0 and f"speed law fastest for scara: cycle time {record['speed_law']['duration']:.6g} s" in text


@pytest.mark.parametrize(
    ("options", "message"),
    [
        (
            ["--speed-law", "fastest"],
            "--arm: --speed-law fastest times the path for an arm; expected --arm NAME with --speed-law fastest",
        ),
        (
            ["--arm", "scara"],
            "--arm: --speed-law paper plans the same path for every arm; expected --arm all, or "
            "--arm NAME with --speed-law fastest",
        ),
        (["--arm", "all", "--speed-law", "fastest"], "--arm: --speed-law fastest times the path for an arm"),
        (["--corner-speed", "0.2"], "--corner-speed: the paper's law moves at vmax everywhere"),
    ],
)
def test_plan_refusals_are_one_line(
    capsys: pytest.CaptureFixture[str], tmp_path: Path, options: list[str], message: str
) -> None:
    out = tmp_path / "plan.csv"
    code, text, err = cli(capsys, "plan", "--csv", str(out), *options)
    assert code == 2 and text == "" and err.count("\n") == 1 and message in err, err
    assert not out.exists()


def test_http_plan_takes_the_speed_law_and_an_arm(client: Any, capsys: pytest.CaptureFixture[str]) -> None:
    _, text, _ = cli(capsys, "plan", "--speed-law", "fastest", "--arm", "cartesian", "--json")
    answer = client.post("/plan", json={"speed_law": "fastest", "arm": "cartesian"})
    assert answer.status_code == 200 and answer.json() == json.loads(text)
    from loopkin.service.motion_responses import PlanResponse

    PlanResponse.model_validate(answer.json())  # the documented schema holds (extra fields forbidden)
    answer = client.post("/plan", json={"speed_law": "fastest", "arm": "cartesian", "samples": True})
    samples = answer.json()["samples"]
    assert answer.status_code == 200 and samples["t"][-1] == json.loads(text)["speed_law"]["duration"]
    _, csv_text, _ = cli(capsys, "plan", "--speed-law", "fastest", "--arm", "cartesian", "--csv", "-")
    answer = client.post("/plan", json={"speed_law": "fastest", "arm": "cartesian"}, headers={"Accept": "text/csv"})
    assert answer.status_code == 200 and answer.text == csv_text  # the CLI's CSV, byte for byte
    answer = client.post("/plan", json={"speed_law": "fastest"})
    assert answer.status_code == 422
    error = answer.json()["error"]
    assert error["parameter"] == "arm" and "speed_law fastest times the path for an arm" in error["message"]


def test_the_paper_law_is_the_default_byte_for_byte(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    for command in (["plan"], ["plan", "--json"], ["plan", "--csv", "-"]):
        _, default, _ = cli(capsys, *command)
        _, paper, _ = cli(capsys, *command, "--speed-law", "paper")
        assert default == paper and "speed_law" not in default
    outputs = []
    for extra in ([], ["--speed-law", "paper"]):
        out = tmp_path / str(len(extra)) / "ur5.script"
        out.parent.mkdir()
        code, text, err = cli(capsys, "export", "--arm", "ur5", "--format", "urscript", "--out", str(out), *extra)
        assert code == 0, err
        outputs.append((text.replace(str(out), "OUT"), out.read_bytes()))
    assert outputs[0] == outputs[1] and "speed law" not in outputs[0][0]


def test_the_law_times_the_paper_plan_as_is() -> None:
    """One path in solve: the paper's law answers the plan itself (the same object: every output as before)."""
    plan = api.PlanRequest().trajectory()
    law = api.SpeedRequest().law()
    assert law.timed(plan, None, api.SpeedRequest()) is plan and law.dt(1e-3) == 1e-3
    assert law.shortest_segment(plan) == plan.shortest_segment
    with pytest.raises(InvalidInput, match=r"^arm: speed_law fastest times the path for an arm"):
        FASTEST.timed(plan, None, FASTEST_LAW)


def test_segment_times_are_where_the_law_changes_piece() -> None:
    from loopkin.robots import load_arm

    plan = api.PlanRequest().trajectory()
    timed = FASTEST.retime(plan, load_arm("scara"), FASTEST_LAW)
    times = segment_times(timed)
    step = 1e-7
    t = np.arange(0.0, timed.duration, step)
    piece = timed.law.sample(t).piece
    changes = t[np.flatnonzero(np.diff(piece)) + 1]  # the first sample on each new piece
    assert changes.size == times.size - 2 and times[0] == 0.0 and times[-1] == timed.duration
    np.testing.assert_allclose(times[1:-1], changes, rtol=0, atol=2 * step)


def test_check_resolution_applies_to_the_retimed_plan() -> None:
    """A blend of tolerance 1e-8 m: the fastest law passes its arc in ~40 µs, so at the law's 0.1 ms no sample would
    lie on it (the old code solved it so); refused naming dt, and solved at 10 µs."""
    path = api.PlanRequest(corners="blend", tolerance=1e-8)
    with pytest.raises(InvalidInput, match=r"^dt: dt=0\.0001 s would leave the shortest segment \(4e-05 s\)"):
        api.solve(api.SolveRequest(path=path, arm="scara", speed=FASTEST_LAW))
    fine = api.PlanRequest(corners="blend", tolerance=1e-8, dt=1e-5)
    result = api.solve(api.SolveRequest(path=fine, arm="scara", speed=FASTEST_LAW, validate=False))
    (solution,) = result.solutions
    on_arc = np.asarray(solution.samples.segment_names) == "c1.arc"
    assert on_arc.sum() >= api.SAMPLES_PER_SEGMENT


def test_plan_of_the_panda_is_the_path_solve_plans_for_it(capsys: pytest.CaptureFixture[str]) -> None:
    """``plan --arm panda --speed-law fastest`` plans the path ``solve --arm panda`` does (the Panda's own defaults:
    clothoid transitions), so the two give one cycle time (1e-12 relative); without them the Panda's jerk law stops
    at T1 and T2 and takes longer."""
    options = ("--arm", "panda", "--speed-law", "fastest")
    code, out, err = cli(capsys, "plan", *options, "--json")
    assert code == 0, err
    plan = json.loads(out)
    code, out, err = cli(capsys, "solve", *options, "--json")
    assert code == 0, err
    solved = json.loads(out)  # one arm: one object
    assert plan["speed_law"]["duration"] == pytest.approx(solved["speed_law"]["duration"], rel=1e-12)
    code, out, err = cli(capsys, "plan", *options, "--transition", "none", "--json")
    assert code == 0, err
    assert json.loads(out)["speed_law"]["duration"] > 1.1 * plan["speed_law"]["duration"]
