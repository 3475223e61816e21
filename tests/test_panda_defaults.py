"""Issue 23: the Panda out of the box in Python, on the command line and over HTTP alike. A request whose ``vmax``
and ``transition`` are not given takes the one arm's own (``ArmSpec.plan_defaults``, stated by ``loopkin arms``);
a value given always wins; every other arm, and ``arm: all``, keep the paper's 0.25 m/s without transitions."""

from __future__ import annotations

import json
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from cli_run import run
from loopkin import api
from loopkin.errors import JointLimitExceeded
from served import Server, http

PANDA_VMAX = 0.14  # [m/s] what `loopkin arms` states for the Panda (test_first_hour checks the text)


def _public(record: dict[str, Any]) -> dict[str, Any]:
    """A solve record as the service gives it: the URDF path cut to the file name (the server shows no paths)."""
    return {**record, "urdf": Path(str(record["urdf"])).name}


@pytest.fixture(scope="module")
def panda() -> api.SolveResult:
    return api.solve(api.SolveRequest(arm="panda"))


@pytest.fixture(scope="module")
def server() -> Iterator[Server]:
    s = Server()
    yield s
    s.stop()


def _post(server: Server, route: str, body: dict[str, Any]) -> tuple[int, bytes]:
    status, _, answer, _ = http(server.port, "POST", route, json.dumps(body).encode(), timeout=300.0)
    return status, answer


def test_the_request_takes_the_arms_own_path_options() -> None:
    request = api.SolveRequest(arm="panda")
    assert (request.path.vmax, request.path.transition) == (PANDA_VMAX, "clothoid")
    assert (request.given_path.vmax, request.given_path.transition) == (None, None)
    assert api.SolveRequest(arm="panda").plan_defaults == {"transition": "clothoid", "vmax": PANDA_VMAX}
    # a value given wins, each on its own
    given = api.SolveRequest(api.PlanRequest(vmax=0.1), arm="panda").path
    assert (given.vmax, given.transition) == (0.1, "clothoid")
    given = api.SolveRequest(api.PlanRequest(transition="none"), arm="panda").path
    assert (given.vmax, given.transition) == (PANDA_VMAX, "none")
    # every arm without its own, all arms together, a URDF and a plan alone: the paper's
    for arm in (*api.registry_names(), api.ALL_ARMS):
        if arm != "panda":
            path = api.SolveRequest(arm=arm).path
            assert (path.vmax, path.transition) == (0.25, "none"), arm
    urdf = api.SolveRequest(urdf="urdf/my_arm.urdf", tool_frame="tool").path
    assert (urdf.vmax, urdf.transition) == (0.25, "none")
    alone = api.plan(api.PlanRequest()).trajectory
    assert alone.v_max == 0.25 and alone.options.transition == "none"


def test_the_python_panda_passes_every_check(panda: api.SolveResult) -> None:
    assert panda.passed and not panda.failed
    (solution,) = panda.solutions
    assert solution.checks and all(check.passed for check in solution.checks), [str(c) for c in solution.checks]
    plan = panda.trajectory
    assert plan.v_max == PANDA_VMAX and plan.options.transition == "clothoid"
    # independently of the plan's own numbers: the sampled tool positions, differenced, move at most at the speed
    s = panda.samples
    speed = np.linalg.norm(np.diff(s.position, axis=0), axis=1) / np.diff(s.t)
    np.testing.assert_allclose(speed.max(), PANDA_VMAX, rtol=1e-3)  # chord/arc on a 1 ms step: ≪ 1e-3
    # and the joints stay inside the limits `loopkin arms --limits panda` gives (central differences of q)
    rows = api.limits_table("panda")["joints"]
    q, t = solution.joint_positions, solution.motion.t
    qd = np.gradient(q, t, axis=0)
    qdd = np.gradient(qd, t, axis=0)
    for j, row in enumerate(rows):
        assert row["lower"] <= q[:, j].min() and q[:, j].max() <= row["upper"], row["joint"]
        assert np.abs(qd[:, j]).max() <= row["velocity"] * (1 + 1e-3), row["joint"]  # 1e-3: the difference's error
        assert np.abs(qdd[1:-1, j]).max() <= row["acceleration"] * 1.01, row["joint"]  # 1 %: second differences


def test_python_cli_and_http_give_the_same_panda_answer(
    panda: api.SolveResult, server: Server, capsys: pytest.CaptureFixture[str]
) -> None:
    python = _public(panda.records()[0])
    code, out, err = run(capsys, "solve", "--arm", "panda", "--json")
    assert code == 0, err
    assert _public(json.loads(out)) == python
    status, body = _post(server, "/solve", {"arm": "panda"})
    assert status == 200, body[:500]
    assert json.loads(body) == python


def test_an_explicit_vmax_wins_everywhere(
    panda: api.SolveResult, server: Server, capsys: pytest.CaptureFixture[str]
) -> None:
    slower = api.solve(api.SolveRequest(api.PlanRequest(vmax=0.1), arm="panda"))
    assert slower.passed and slower.trajectory.v_max == 0.1 and slower.trajectory.options.transition == "clothoid"
    python = _public(slower.records()[0])
    assert python["peaks"] != _public(panda.records()[0])["peaks"]  # a different motion, not the default's
    code, out, err = run(capsys, "solve", "--arm", "panda", "--vmax", "0.1", "--json")
    assert code == 0 and _public(json.loads(out)) == python, err
    status, body = _post(server, "/solve", {"arm": "panda", "vmax": 0.1})
    assert status == 200 and json.loads(body) == python, body[:500]
    # an explicit transition wins too: without clothoids the Panda's jerk limit refuses every speed
    with pytest.raises(JointLimitExceeded):
        api.solve(api.SolveRequest(api.PlanRequest(transition="none"), arm="panda"))
    status, body = _post(server, "/solve", {"arm": "panda", "transition": "none"})
    assert status == 422 and json.loads(body)["error"]["quantity"] == "jerk", body[:500]


def test_other_arms_answer_byte_for_byte_as_with_the_papers_values(server: Server) -> None:
    """Null (not given) and the paper's 0.25 m/s without transitions give the same bytes for an arm without its own
    options, and ``arm: all`` on /replay keeps the paper's speed though the Panda has its own."""
    for arm in ("ur5", "scara"):
        status, default = _post(server, "/solve", {"arm": arm})
        explicit = _post(server, "/solve", {"arm": arm, "vmax": 0.25, "transition": "none"})
        nulls = _post(server, "/solve", {"arm": arm, "vmax": None, "transition": None})
        assert status == 200 and explicit == (200, default) and nulls == (200, default), arm
    status, plan = _post(server, "/plan", {})
    assert status == 200 and _post(server, "/plan", {"vmax": 0.25, "transition": "none"}) == (200, plan)
    assert json.loads(plan)["timing"]["t_e"] == pytest.approx(0.813681, abs=1e-6)  # the paper's corner at 0.25 m/s


def test_compare_takes_the_arms_speed_not_its_transition(capsys: pytest.CaptureFixture[str]) -> None:
    """compare plans each strategy itself: the Panda's own speed is its common speed, its own transition is not
    refused (only one given is), in Python as on the command line."""
    request = api.SolveRequest(arm="panda")
    answer = api.compare(request, strategies=["loop"], fit_samples=300)
    code, out, err = run(capsys, "compare", "--arm", "panda", "--strategies", "loop", "--fit-samples", "300", "--json")
    assert code == 0, err
    assert json.loads(out) == json.loads(json.dumps(answer.record()))
    assert answer.comparison.common_speed == PANDA_VMAX
    from loopkin.errors import InvalidInput

    with pytest.raises(InvalidInput, match="transition"):
        api.compare(api.SolveRequest(api.PlanRequest(transition="clothoid"), arm="panda"), strategies=["loop"])


def test_the_schema_says_null_is_the_arms_own() -> None:
    from loopkin.service.app import create_app

    schema = create_app().openapi()["components"]["schemas"]
    for body in ("SolveBody", "PlanBody", "FitBody", "ReplayBody", "ExportBody"):
        fields = schema[body]["properties"]
        for name, table in (("vmax", "0.25"), ("transition", '"none"')):
            field = fields[name]
            # not the table's value any more (it depends on the arm); FastAPI leaves a null default out, as for delta
            assert field.get("default") is None and {"type": "null"} in field["anyOf"], (body, name)
            assert f"the one arm's own where `loopkin arms` states one, else {table}" in field["description"]
    compare = schema["CompareBody"]["properties"]["transition"]
    assert compare["default"] == "none" and compare["enum"] == ["none"]
