"""``--hold`` and ``--home`` (your own URDF and the registry arms), and the tool-task options (``--orientation``,
``--tool-rpy``, ``--ik``) of ``fit``, ``place`` and ``compare``: they change the result where they should, and a
combination an arm cannot take is one line, exit 2."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin
import pytest

from cli_run import run, run_json
from loopkin.arms.base import PAPER_CENTRE, PAPER_HEADING
from urdf_maker import write


@pytest.fixture(scope="module")
def urdf(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return write(tmp_path_factory.mktemp("urdf"))


def _solve(capsys: pytest.CaptureFixture[str], urdf: Path, *options: str) -> dict[str, Any]:
    doc: dict[str, Any] = run_json(capsys, "solve", "--urdf", str(urdf), "--tool-frame", "tool", "--json", *options)
    return doc


def test_hold_names_the_held_joints_and_their_values(capsys: pytest.CaptureFixture[str], urdf: Path) -> None:
    """axis (5 rows) on the 6R test arm leaves one joint: held at 0 (its home) by default, at 0.5 with
    --hold j6=0.5; free (3 rows) leaves three. Held joints stay exactly at their value (q̇ = q̈ = 0 there is the rule,
    so the bound is 0) and every check still passes; the other joints move differently."""
    default = _solve(capsys, urdf, "--orientation", "axis")
    held = _solve(capsys, urdf, "--orientation", "axis", "--hold", "j6=0.5")
    assert default["orientation"]["held"] == {"j6": 0.0} and held["orientation"]["held"] == {"j6": 0.5}
    assert held["passed"] and held["peaks"]["q_min"]["j6"] == held["peaks"]["q_max"]["j6"] == 0.5
    # The same tool path with the spin held elsewhere: j1 differs (by more than round-off, 1e-6 rad).
    assert abs(held["peaks"]["q_max"]["j1"] - default["peaks"]["q_max"]["j1"]) > 1e-6
    three = _solve(capsys, urdf, "--orientation", "free", "--hold", "j4=0.3", "--hold", "j5=0.2", "--hold", "j6=-0.1")
    assert three["passed"] and three["orientation"]["held"] == {"j4": 0.3, "j5": 0.2, "j6": -0.1}
    assert all(three["peaks"]["q_min"][j] == three["peaks"]["q_max"][j] for j in ("j4", "j5", "j6"))
    # Fewer names than the task leaves: the arm's own hold list (from the tool back) fills the rest.
    two = _solve(capsys, urdf, "--orientation", "free", "--hold", "j4=0.3")
    assert list(two["orientation"]["held"]) == ["j4", "j6", "j5"] and two["orientation"]["held"]["j4"] == 0.3


def test_home_moves_the_default_base_by_the_rule(capsys: pytest.CaptureFixture[str], urdf: Path) -> None:
    """--home j3=0.3: the default base follows the new home, so that FK of that home (Pinocchio on the URDF, read
    here independently) puts the tool at the corner's centre with x along B→M (1e-12 m, 1e-12 rad)."""
    doc = _solve(capsys, urdf, "--home", "j3=0.3")
    assert doc["passed"]
    model = pin.buildModelFromUrdf(str(urdf))
    data = model.createData()
    q = np.zeros(model.nq)
    q[model.joints[model.getJointId("j3")].idx_q] = 0.3
    pin.framesForwardKinematics(model, data, q)
    tool = pin.SE3(np.array(doc["base"])) * data.oMf[model.getFrameId("tool")]
    np.testing.assert_allclose(tool.translation, PAPER_CENTRE, atol=1e-12)
    assert abs(np.arctan2(tool.rotation[1, 0], tool.rotation[0, 0]) - PAPER_HEADING) <= 1e-12
    default = _solve(capsys, urdf)
    assert np.abs(np.array(doc["base"]) - np.array(default["base"])).max() > 1e-3  # the base did move


def test_hold_on_a_registry_arm(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, err = run(capsys, "solve", "--arm", "xarm7", "--hold", "joint3=0.1", "--json")
    doc = json.loads(out)
    assert code == 0 and doc["passed"] and doc["orientation"]["held"] == {"joint3": 0.1}, err
    assert doc["peaks"]["q_min"]["joint3"] == doc["peaks"]["q_max"]["joint3"] == 0.1


@pytest.mark.parametrize(
    ("options", "words"),
    [
        (("--orientation", "axis", "--hold", "j9=0"), ["--hold: unknown joint 'j9'", "j1, j2, j3, j4, j5, j6"]),
        (("--home", "wrist=0"), ["--home: unknown joint 'wrist'", "j1, j2, j3, j4, j5, j6"]),
        (("--orientation", "axis", "--hold", "j6=3"), ["--hold", "j6=3", "[-2.5, 2.5]"]),
        (("--home", "j2=-4"), ["--home", "j2=-4", "[-2.5, 2.5]"]),
        (("--hold", "j6=0.5"), ["--hold", "fixed", "0 to hold", "--orientation"]),
        (("--orientation", "axis", "--hold", "j5=0", "--hold", "j6=0"), ["--hold", "1 to hold, 2 named"]),
        (("--orientation", "axis", "--hold", "j6=0.1", "--hold", "j6=0.2"), ["--hold", "'j6' is named twice"]),
        (("--home", "j3=0.3", "--orientation", "axis", "--hold", "j3=0.2"), ["--hold", "home 0.3 and hold 0.2"]),
        (("--hold", "j6"), ["--hold", "JOINT=VALUE"]),
        (("--home", "j6=nan"), ["--home", "JOINT=VALUE"]),
    ],
)
def test_bad_hold_and_home_are_one_line(
    capsys: pytest.CaptureFixture[str], urdf: Path, options: tuple[str, ...], words: list[str]
) -> None:
    code, out, err = run(capsys, "solve", "--urdf", str(urdf), "--tool-frame", "tool", *options)
    assert code == 2 and out == "" and err.count("\n") == 1, err
    assert all(w in err for w in words), err


def test_hold_and_home_refused_where_they_mean_nothing(capsys: pytest.CaptureFixture[str]) -> None:
    code, _, err = run(capsys, "solve", "--arm", "scara", "--home", "theta1=0")
    assert code == 2 and err.count("\n") == 1 and "paper's arms" in err
    code, _, err = run(capsys, "solve", "--hold", "theta1=0")  # --arm all
    assert code == 2 and err.count("\n") == 1 and "--hold together with a single --arm" in err


def _fit(capsys: pytest.CaptureFixture[str], *options: str) -> dict[str, Any]:
    doc: dict[str, Any] = run_json(capsys, "fit", "--samples", "300", "--json", *options)
    return doc


def test_fit_takes_the_tool_task(capsys: pytest.CaptureFixture[str]) -> None:
    """UR5: position only (the wrist held at home) gives another fastest speed than the held orientation; the
    numerical IK gives the closed form's (two solvers, one answer: 1e-9 relative, their q agree to ~1e-11 rad)."""
    fixed = _fit(capsys, "--arm", "ur5")
    free = _fit(capsys, "--arm", "ur5", "--orientation", "free")
    numerical = _fit(capsys, "--arm", "ur5", "--ik", "numerical")
    assert (fixed["orientation"], fixed["ik"]) == ("fixed", "analytic")
    assert (free["orientation"], free["ik"]) == ("free", "numerical") and numerical["ik"] == "numerical"
    assert abs(free["v_max"] / fixed["v_max"] - 1) > 1e-3  # measured 1.7e-3
    assert numerical["v_max"] == pytest.approx(fixed["v_max"], rel=1e-9)
    # Turning the target about the vertical only turns wrist_3 (its axis is tool0's z) by a constant: the same
    # speed (1e-9 relative). Tilting the tool 0.3 rad moves every joint: another speed.
    spun = _fit(capsys, "--arm", "ur5", "--tool-rpy", "3.141592653589793,0,1.0")
    assert spun["orientation"] == "fixed" and spun["v_max"] == pytest.approx(fixed["v_max"], rel=1e-9)
    tilted = _fit(capsys, "--arm", "ur5", "--tool-rpy", "2.841592653589793,0,0.6435011087932844")
    assert abs(tilted["v_max"] / fixed["v_max"] - 1) > 1e-3


def test_fit_and_place_take_your_own_urdf(capsys: pytest.CaptureFixture[str], urdf: Path) -> None:
    """fit on the test URDF with the spin held at 0.5: the same number as place's default base reports (place
    re-fits its default in full: the same fit) — and not the number with the default hold."""
    own = ("--urdf", str(urdf), "--tool-frame", "tool", "--orientation", "axis")
    held = _fit(capsys, *own, "--hold", "j6=0.5")
    default = _fit(capsys, *own)
    assert held["arm"] == "testarm" and held["v_max"] != default["v_max"]
    code, out, err = run(
        capsys,
        "place",
        *own,
        "--hold",
        "j6=0.5",
        "--json",
        "--reach",
        "0",
        "--maxiter",
        "1",
        "--popsize",
        "3",
        "--yaw-range",
        "0.01",
    )
    assert code == 0, err
    doc = json.loads(out)
    assert doc["arm"] == "testarm" and doc["default"]["fit"]["orientation"] == "axis"
    assert doc["default"]["score"] == pytest.approx(
        _fit(capsys, *own, "--hold", "j6=0.5", "--samples", "1500")["v_max"], rel=1e-12
    )


def test_compare_takes_the_tool_task(capsys: pytest.CaptureFixture[str]) -> None:
    """UR5, loop and stop: position only changes each strategy's fastest speed; each fit says its task."""
    common = ("compare", "--arm", "ur5", "--samples", "200", "--strategies", "loop,stop", "--json")
    fixed = run_json(capsys, *common)
    free = run_json(capsys, *common, "--orientation", "free")
    assert {f["orientation"] for f in fixed["fits"]} == {"fixed"} and {f["orientation"] for f in free["fits"]} == {
        "free"
    }
    for a, b in zip(fixed["fits"], free["fits"], strict=True):
        assert a["strategy"] == b["strategy"] and abs(a["v_max"] / b["v_max"] - 1) > 1e-4


@pytest.mark.parametrize(
    ("argv", "words"),
    [
        (("fit", "--arm", "ur5", "--ik", "analytic", "--orientation", "axis"), ["--ik", "closed-form", "numerical"]),
        (("fit", "--arm", "ur5", "--orientation", "free", "--tool-rpy", "0,0,0"), ["--tool-rpy", "free"]),
        (("fit", "--orientation", "free"), ["--orientation together with a single --arm"]),
        (("place", "--arm", "scara", "--orientation", "fixed"), ["--orientation", "6 joints", "free"]),
        (("place", "--arm", "panda", "--ik", "analytic"), ["--ik", "closed-form"]),
        (("place", "--arm", "ur5", "--hold", "wrist_3_joint=0"), ["--hold", "0 to hold"]),
        (("compare", "--arm", "z1", "--ik", "analytic"), ["--ik", "closed-form"]),
        (("compare", "--arm", "cartesian", "--orientation", "axis"), ["--orientation", "5 joints"]),
        (("compare", "--arm", "ur5", "--hold", "nope=0", "--orientation", "free"), ["unknown joint 'nope'"]),
    ],
)
def test_bad_task_combinations_are_one_line(
    capsys: pytest.CaptureFixture[str], argv: tuple[str, ...], words: list[str]
) -> None:
    code, out, err = run(capsys, *argv)
    assert code == 2 and out == "" and err.count("\n") == 1, err
    assert all(w in err for w in words), err
