"""``--speed-law fastest`` on ``solve`` and ``fit``, in the Python API and over HTTP (issue 24).

What is checked, and against what:

- the CLI's fastest SCARA motion is faster than the paper's law at its own fitted speed (``fit``'s cycle time, a
  second algorithm), passes every cross-check of ``solve`` and holds every limit (peak ≤ limit·(1 + 1e-9)), at the
  law's sampling (0.1 ms) and at 10× finer (10 µs);
- ``--corner-speed 0.25 --corner-hold 0.02`` holds 0.25 m/s (1e-9) on the held stretches, measured on the solved
  tool velocity (Pinocchio's frame velocity of q, q̇, not the plan's);
- ``fit --speed-law fastest``: the cycle time is solve's duration; each binding limit is reached (utilisation within
  1e-6 of 1) and none exceeded;
- the real ``loopkin serve`` answers ``/solve`` and ``/fit`` with ``speed_law`` exactly as the CLI's JSON;
- bad input: one line naming the option, exit 2 (HTTP 422), no file written;
- ``--speed-law paper`` (the default) prints byte for byte what ``solve`` printed before the option existed.
"""

from __future__ import annotations

import json
import re
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from cli_run import run as cli  # the in-process CLI runner beside the tests
from cli_run import run_json, spawn
from loopkin import api
from loopkin.errors import InvalidInput
from loopkin.params import PARAMS
from loopkin.speedlaw import held_stretches

#: Relative slack of a limit: the law holds every limit strictly (speedlaw's TOLERANCE is −1e-9).
LIMIT_SLACK = 1e-9
#: A parameter's Python spelling (a table name with an underscore) as a word of a message: the CLI shows options.
PYTHON_NAME = re.compile(r"(?<![\w-])(" + "|".join(name for name in PARAMS if "_" in name) + r")\b")


def _peaks_within_limits(record: dict[str, Any]) -> None:
    """Every joint's |q̇| and |τ| peak ≤ its limit·(1 + LIMIT_SLACK), and q within its range, from solve's JSON."""
    peaks, limits = record["peaks"], record["limits"]
    for joint in record["joints"]:
        for peak, bound in (("qd", "velocity"), ("tau", "effort")):
            limit = limits[bound][joint]
            if limit is not None:
                assert peaks[peak][joint]["abs_max"] <= limit * (1 + LIMIT_SLACK), (joint, peak)
        assert peaks["q_min"][joint] >= limits["position_lower"][joint] - 1e-12
        assert peaks["q_max"][joint] <= limits["position_upper"][joint] + 1e-12


@pytest.fixture(scope="module")
def fastest_scara() -> dict[str, Any]:
    run = spawn("solve", "--arm", "scara", "--speed-law", "fastest", "--json", module="loopkin", timeout=300)
    assert run.returncode == 0, run.stderr
    record: dict[str, Any] = json.loads(run.stdout)
    return record


def test_cli_fastest_solve_beats_the_paper_fit_and_holds_every_limit(
    fastest_scara: dict[str, Any], capsys: pytest.CaptureFixture[str]
) -> None:
    paper_cycle = run_json(capsys, "fit", "--arm", "scara", "--json")["cycle_time"]
    law = fastest_scara["speed_law"]
    assert law["name"] == "fastest" and law["dt"] == api.FASTEST_DT
    assert law["duration"] < paper_cycle  # measured 0.1235 s against 0.2627 s
    assert fastest_scara["passed"] and all(c["passed"] for c in fastest_scara["checks"].values())
    assert {"fd_qd", "fd_qdd", "power_balance"} <= set(fastest_scara["checks"])  # the checks ran, at 0.1 ms
    _peaks_within_limits(fastest_scara)


def test_limits_hold_at_ten_times_finer_sampling() -> None:
    request = api.SolveRequest(
        path=api.PlanRequest(dt=api.FASTEST_DT / 10), arm="scara", speed=api.SpeedRequest(speed_law="fastest")
    )
    result = api.solve(request)
    (solution,) = result.solutions
    assert solution.passed  # every cross-check and the limit check (value ≤ limit) at 10 µs
    limits = solution.arm.limits
    for value, quantity in ((solution.motion.qd, "velocity"), (solution.tau, "effort")):
        bound = limits.bounds(quantity)[1]
        finite = np.isfinite(bound)
        assert np.all(np.abs(value[:, finite]) <= bound[finite] * (1 + LIMIT_SLACK)), quantity
    assert result.records()[0]["speed_law"]["dt"] == api.FASTEST_DT / 10


def test_a_coarser_dt_is_replaced_by_the_fastest_laws_and_said(
    fastest_scara: dict[str, Any], capsys: pytest.CaptureFixture[str]
) -> None:
    """dt = 1 ms (the default) fails the finite-difference checks on the fastest law (its acceleration steps every
    few tens of µs); the law is sampled at 0.1 ms instead, and the JSON says so."""
    code, out, err = cli(capsys, "solve", "--arm", "scara", "--speed-law", "fastest", "--dt", "0.001", "--json")
    assert code == 0, err
    assert json.loads(out) == fastest_scara  # in-process and subprocess, the same document
    t = np.arange(0.0, fastest_scara["speed_law"]["duration"], api.FASTEST_DT)
    assert t.size > 1000  # 0.1 ms over ~0.124 s


def test_corner_speed_is_held_on_the_stretches(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, err = cli(
        capsys,
        "solve",
        "--arm",
        "scara",
        "--speed-law",
        "fastest",
        "--corner-speed",
        "0.25",
        "--corner-hold",
        "0.02",
        "--json",
    )
    assert code == 0, err
    record = json.loads(out)
    assert record["passed"] and record["speed_law"]["corner_speed"] == 0.25
    _peaks_within_limits(record)
    speed = api.SpeedRequest(speed_law="fastest", corner_speed=0.25, corner_hold=0.02)
    result = api.solve(api.SolveRequest(arm="scara", speed=speed))
    (solution,) = result.solutions
    plan = api.PlanRequest().trajectory()
    held = held_stretches(plan, 0.25, 0.02)
    assert held is not None and len(held.stretches) == 2
    distance = solution.samples.distance
    # the solved tool's speed (Pinocchio frame velocity, checked by fk_velocity against the plan to 1e-10 m/s)
    tool_speed = np.linalg.norm(solution.samples.velocity, axis=1)
    inside = np.zeros(distance.size, dtype=bool)
    for lo, hi in held.stretches:
        inside |= (distance > lo + 1e-9) & (distance < hi - 1e-9)
    assert inside.sum() > 50  # both held stretches are sampled
    np.testing.assert_allclose(tool_speed[inside], 0.25, rtol=0, atol=1e-9)
    plain = api.solve(api.SolveRequest(arm="scara", speed=api.SpeedRequest(speed_law="fastest")))
    assert result.records()[0]["speed_law"]["duration"] > plain.records()[0]["speed_law"]["duration"]


def test_fit_fastest_cycle_time_and_binding(fastest_scara: dict[str, Any], capsys: pytest.CaptureFixture[str]) -> None:
    code, out, err = cli(capsys, "fit", "--arm", "scara", "--speed-law", "fastest", "--json")
    assert code == 0, err
    fit = json.loads(out)
    assert fit["cycle_time"] == fastest_scara["speed_law"]["duration"]  # one law, the same number
    assert fit["feasible"] and fit["binding"]
    limits = fastest_scara["limits"]
    for b in fit["binding"]:
        assert b["limit"] == limits[b["quantity"]][b["joint"]]
        assert b["stretches"] and all(0.0 <= lo < hi for lo, hi in b["stretches"])
        # a binding limit is reached on the solved motion (sampled at 0.1 ms: within 1e-6 of it)
        assert fit["utilisation"][b["joint"]][b["quantity"]] >= 1 - 1e-6, b
    for joint, row in fit["utilisation"].items():
        for quantity, ratio in row.items():
            assert ratio is None or ratio <= 1 + LIMIT_SLACK, (joint, quantity)
    code, text, err = cli(capsys, "fit", "--arm", "scara", "--speed-law", "fastest")
    assert code == 0 and text.startswith("scara: fastest law, cycle time 0.12") and " binds at s = " in text


def test_the_paper_law_is_the_default_byte_for_byte(capsys: pytest.CaptureFixture[str]) -> None:
    for command in ("solve", "fit"):
        _, default, _ = cli(capsys, command, "--arm", "cartesian", "--json")
        _, paper, _ = cli(capsys, command, "--arm", "cartesian", "--speed-law", "paper", "--json")
        assert default == paper and "speed_law" not in json.loads(default)


@pytest.mark.parametrize(
    ("options", "start"),
    [
        (["--corner-speed", "0"], "--corner-speed: 0.0 is out of range"),
        (["--corner-speed", "-1"], "--corner-speed: -1.0 is out of range"),
        (["--corner-speed", "inf"], "--corner-speed: "),
        (["--corner-speed", "nan"], "--corner-speed: "),
        (["--tool-speed-max", "0"], "--tool-speed-max: 0.0 is out of range"),
        (["--tool-acc-max", "0"], "--tool-acc-max: 0.0 is out of range"),
        (["--tool-acc-max", "-2"], "--tool-acc-max: -2.0 is out of range"),
        (["--tool-acc-max", "nan"], "--tool-acc-max: "),
        (["--tool-acc-max", "inf"], "--tool-acc-max: "),
        (["--corner-speed", "0.25", "--corner-hold", "-0.01"], "--corner-hold: -0.01 is out of range"),
        (["--corner-speed", "50"], "--corner-speed: 50 m/s is above what theta2 velocity"),
        (["--corner-speed", "0.25", "--corner-hold", "5"], "--corner-hold: 5 m is longer than the straight leg"),
        (["--corner-hold", "0.01"], "--corner-hold: given without --corner-speed; expected --corner-speed V with"),
        (["--corners", "blend", "--corner-speed", "0.25"], "--corner-speed: the path has no loop corner"),
    ],
)
def test_bad_speed_options_are_one_line_exit_2_nothing_written(
    capsys: pytest.CaptureFixture[str], tmp_path: Path, options: list[str], start: str
) -> None:
    out_csv = tmp_path / "motion.csv"
    code, out, err = cli(capsys, "solve", "--arm", "scara", "--speed-law", "fastest", "--csv", str(out_csv), *options)
    assert code == 2 and out == ""
    assert err.count("\n") == 1 and start in err, err
    assert not PYTHON_NAME.search(err), err  # the CLI's words only: --corner-speed, not corner_speed
    assert not out_csv.exists()


@pytest.mark.parametrize("option", [["--corner-speed", "0.25"], ["--tool-speed-max", "1"], ["--tool-acc-max", "20"]])
def test_fastest_options_with_the_paper_law_are_refused(capsys: pytest.CaptureFixture[str], option: list[str]) -> None:
    for command in ("solve", "fit"):
        code, out, err = cli(capsys, command, "--arm", "scara", *option)
        assert code == 2 and out == "" and err.count("\n") == 1
        assert f"{option[0]}: the paper's law moves at vmax everywhere" in err, err


def test_tool_acc_max_with_jerk_limits(capsys: pytest.CaptureFixture[str]) -> None:
    """The Panda's table has jerk limits: ``--tool-acc-max`` 3 m/s² is taken by the jerk-limited law (the bound
    itself, at fine sampling: tests/test_speed_law_jerk.py); the answer records it, lists it among the binding
    limits (limit 3, stretches within the path) and is slower than the law without it."""
    fit = run_json(capsys, "fit", "--arm", "panda", "--speed-law", "fastest", "--tool-acc-max", "3", "--json")
    assert fit["feasible"] and fit["speed_law"]["tool_acc_max"] == 3.0
    acc = [b for b in fit["binding"] if (b["joint"], b["quantity"]) == ("tool", "tool acceleration")]
    assert len(acc) == 1 and acc[0]["limit"] == 3.0 and acc[0]["stretches"], fit["binding"]
    free = run_json(capsys, "fit", "--arm", "panda", "--speed-law", "fastest", "--json")
    assert fit["cycle_time"] > free["cycle_time"]
    assert "tool_acc_max" not in free["speed_law"]


# ``plan --speed-law fastest`` times the path for ``--arm`` (and without one is a one-line refusal naming --arm):
# tests/test_speed_law_wiring.py.


def test_python_api_refuses_bad_laws() -> None:
    with pytest.raises(InvalidInput, match=r"^speed_law: unknown speed law 'fast'; expected paper or fastest$"):
        api.solve(api.SolveRequest(arm="scara", speed=api.SpeedRequest(speed_law="fast")))


# --- HTTP: the real server as a subprocess ---------------------------------------------------------------------


@pytest.fixture(scope="module")
def server() -> Iterator[Any]:
    from test_service_process import Server  # the loopback server helper beside the tests

    s = Server()
    try:
        yield s
    finally:
        s.stop()


def _post(server: Any, path: str, body: dict[str, Any]) -> tuple[int, Any]:
    from test_service_process import http

    status, _, data, _ = http(server.port, "POST", path, json.dumps(body).encode(), timeout=120.0)
    return status, json.loads(data)


def test_http_solve_and_fit_equal_the_cli(
    server: Any, fastest_scara: dict[str, Any], capsys: pytest.CaptureFixture[str]
) -> None:
    status, doc = _post(server, "/solve", {"arm": "scara", "speed_law": "fastest"})
    # the service names the URDF by its file name only (no server path unless asked: GET /health?verbose)
    assert status == 200 and doc == {**fastest_scara, "urdf": Path(fastest_scara["urdf"]).name}
    code, out, err = cli(capsys, "fit", "--arm", "scara", "--speed-law", "fastest", "--corner-speed", "0.25", "--json")
    assert code == 0, err
    status, doc = _post(server, "/fit", {"arm": "scara", "speed_law": "fastest", "corner_speed": 0.25})
    assert status == 200 and doc == json.loads(out)
    from loopkin.service import models

    models.FastestFitResponse.model_validate(doc)  # the documented schema holds (extra fields forbidden)
    models.SolveResponse.model_validate(fastest_scara)


@pytest.mark.parametrize(
    ("body", "parameter"),
    [
        ({"corner_speed": 0.25}, "corner_speed"),
        ({"speed_law": "fastest", "corner_speed": 50.0}, "corner_speed"),
        ({"speed_law": "fastest", "corner_speed": 0.25, "corner_hold": 5.0}, "corner_hold"),
        ({"speed_law": "fastest", "tool_speed_max": -1.0}, "tool_speed_max"),
        ({"speed_law": "fastest", "tool_acc_max": 0.0}, "tool_acc_max"),
        ({"speed_law": "fastest", "tool_acc_max": -3.0}, "tool_acc_max"),
        ({"speed_law": "fast"}, "speed_law"),
    ],
)
def test_http_bad_speed_options_are_422(server: Any, body: dict[str, Any], parameter: str) -> None:
    for path in ("/solve", "/fit"):
        status, doc = _post(server, path, {"arm": "scara", **body})
        assert status == 422, doc
        assert doc["error"]["parameter"] == parameter, doc


def test_jerk_limited_arm_gets_the_jerk_law_and_holds_its_jerk_table() -> None:
    """The Panda's table has jerk limits: the fastest law is the jerk-limited one (it comes to rest at T1 and T2 of
    the paper's loop, whose curvature steps). Joint jerk checked independently of the law, by differences of the
    solved q̈ (J⁻¹ chain) at 0.1 ms: a difference quotient is a mean of q⃛, so it stays within the limit; slack
    1e-9 relative plus 1e-6 rad/s³ (q̈'s rounding, ~1e-12 rad/s², over dt = 1e-4 s)."""
    paper = api.PlanRequest(vmax=0.25, transition="none")  # the paper's loop, not the Panda's own clothoids
    result = api.solve(api.SolveRequest(paper, arm="panda", speed=api.SpeedRequest(speed_law="fastest")))
    (solution,) = result.solutions
    assert solution.passed
    limit = solution.arm.limits.jerk
    assert np.isfinite(limit).all()
    m = solution.motion
    jerk = np.diff(m.qdd, axis=0) / np.diff(m.t)[:, None]
    assert np.all(np.abs(jerk) <= limit * (1 + LIMIT_SLACK) + 1e-6)
    assert np.abs(jerk / limit).max() > 0.9  # the jerk limit is used (it binds somewhere)


def test_why_the_fastest_law_is_sampled_finer() -> None:
    """The reason for :data:`loopkin.api.FASTEST_DT`: at 1 ms the finite-difference cross-checks of ``solve`` fail on
    the fastest law (its acceleration steps at every grid node, tens of µs apart), at 0.1 ms they pass."""
    from loopkin.api.speed import FASTEST
    from loopkin.pipeline import solve_arm
    from loopkin.robots import load_arm

    arm = load_arm("scara")
    plan = FASTEST.timed(api.PlanRequest().trajectory(), arm, api.SpeedRequest(speed_law="fastest"))
    coarse = solve_arm(plan, plan.sample(plan.times(1e-3)), arm, enforce_limits=False)
    failed = {c.name for c in coarse.checks if not c.passed}
    assert failed and failed <= {"fd_qd", "fd_qdd", "power_balance"}, failed
    fine = solve_arm(plan, plan.sample(plan.times(api.FASTEST_DT)), arm)
    assert fine.passed


def test_a_binding_tool_bound_is_named_once_in_fits_text(capsys: pytest.CaptureFixture[str]) -> None:
    """``fit``'s text names a tool bound as "tool speed", not "tool tool speed" (the row's joint is ``tool``), and
    the JSON of the same run lists it as binding with joint ``tool``."""
    options = ("fit", "--arm", "scara", "--speed-law", "fastest", "--tool-speed-max", "1")
    code, out, err = cli(capsys, *options)
    assert code == 0, err
    assert "\n  tool speed (limit 1) binds at s = " in out, out
    assert "tool tool" not in out
    record = run_json(capsys, *options, "--json")
    assert [b["quantity"] for b in record["binding"] if b["joint"] == "tool"] == ["tool speed"]


def test_a_held_corner_speed_over_the_tool_bound_names_the_tool_speed_limit(capsys: pytest.CaptureFixture[str]) -> None:
    """A corner speed the tool bound forbids: one line naming --corner-speed and the "tool speed limit"."""
    code, out, err = cli(
        capsys, "solve", "--arm", "scara", "--speed-law", "fastest", "--tool-speed-max", "0.2", "--corner-speed", "0.25"
    )
    assert code == 2 and out == "" and err.count("\n") == 1, err
    assert "--corner-speed" in err and "tool tool" not in err, err
