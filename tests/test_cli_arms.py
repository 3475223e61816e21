"""CLI for every arm: ``loopkin arms``, ``solve --arm NAME`` with orientation columns, ``--urdf`` and its errors."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from cli_run import run
from urdf_maker import write


def test_arms_lists_every_arm(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, err = run(capsys, "arms", "--json")
    assert code == 0 and err == ""
    doc = {r["name"]: r for r in json.loads(out)}
    assert list(doc) == [
        "anthropomorphic",
        "scara",
        "cartesian",
        "ur3",
        "ur5",
        "ur10",
        "panda",
        "xarm7",
        "kinova",
        "z1",
    ]
    assert doc["ur5"]["ik"] == ["analytic", "numerical"] and doc["panda"]["ik"] == ["numerical"]
    assert (doc["panda"]["dof"], doc["kinova"]["dof"], doc["kinova"]["nq"]) == (7, 6, 9)
    assert doc["panda"]["tool_frame"] == "panda_hand_tcp" and doc["ur5"]["limits_source"]["velocity"] == "URDF"
    code, text, _ = run(capsys, "arms")
    assert code == 0 and text.splitlines()[0].split()[:3] == ["arm", "source", "dof"] and "xarm7" in text


def test_solve_ur5_csv_has_the_tool_rotation(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    """CSV columns t,x,y,z,rx,ry,rz,q_…; rx,ry,rz is the default target (z down, x along B→M) to 1e-9 rad."""
    path = tmp_path / "ur5.csv"
    code, _, err = run(capsys, "solve", "--arm", "ur5", "--csv", str(path))
    assert code == 0, err
    rows = list(csv.reader(path.open()))
    assert rows[0][:8] == ["t", "x", "y", "z", "rx", "ry", "rz", "q_shoulder_pan_joint"]
    assert len(rows[0]) == 7 + 4 * 6
    r = np.array([[float(v) for v in row[4:7]] for row in rows[1:]])
    heading = np.arctan2(0.03, 0.04)
    target = np.array([[np.cos(heading), np.sin(heading), 0], [np.sin(heading), -np.cos(heading), 0], [0, 0, -1]])
    assert max(np.linalg.norm(pin.log3(target.T @ pin.exp3(ri))) for ri in r) <= 1e-9


def test_solve_json_names_orientation_ik_locked(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = run(capsys, "solve", "--arm", "z1", "--orientation", "axis", "--json")
    assert code == 0
    doc = json.loads(out)
    assert doc["orientation"]["mode"] == "axis" and doc["ik"] == "numerical" and doc["passed"]
    assert doc["locked"] == {"jointGripper": 0.0}
    code, out, _ = run(capsys, "solve", "--arm", "scara", "--json")
    assert json.loads(out)["orientation"] == {"mode": "free"} and json.loads(out)["ik"] == "analytic"


def test_paper_arm_csv_header_unchanged(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    path = tmp_path / "a.csv"
    assert run(capsys, "solve", "--arm", "anthropomorphic", "--csv", str(path))[0] == 0
    assert path.open().readline().startswith("t,x,y,z,q_theta1,")


def test_own_urdf(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    urdf = write(tmp_path)
    code, out, err = run(capsys, "solve", "--urdf", str(urdf), "--tool-frame", "tool", "--json")
    assert code == 0, err
    doc = json.loads(out)
    assert doc["arm"] == "testarm" and doc["source"] == "urdf" and doc["passed"]
    code, _, err = run(capsys, "solve", "--urdf", str(urdf), "--tool-frame", "flange")
    assert code == 2 and err.count("\n") == 1 and "link6" in err and "'flange'" in err
    code, _, err = run(capsys, "solve", "--urdf", str(urdf), "--tool-frame", "tool", "--lock", "j7=0")
    assert code == 2 and err.count("\n") == 1 and "j1, j2, j3, j4, j5, j6" in err
    code, _, err = run(capsys, "solve", "--urdf", str(urdf))
    assert code == 2 and "--tool-frame" in err
    code, _, err = run(capsys, "solve", "--arm", "panda", "--ik", "analytic")
    assert code == 2 and err.count("\n") == 1 and "numerical" in err


@pytest.mark.parametrize("name", ["ur3", "ur5", "ur10", "xarm7", "z1"])
def test_default_base_runs_the_paper_corner(capsys: pytest.CaptureFixture[str], name: str) -> None:
    """`loopkin solve --arm NAME` out of the box: the paper's corner at its 0.25 m/s, inside every limit (solve's
    limit check), every cross-check passing (exit 0)."""
    code, out, err = run(capsys, "solve", "--arm", name, "--json")
    assert code == 0 and err == "", err
    doc = json.loads(out)
    assert doc["passed"] and all(c["passed"] for c in doc["checks"].values())


@pytest.mark.parametrize(
    ("name", "paper", "words", "way_through"),
    [
        ("kinova", [], ["j2s6s200_joint_1 velocity", "--vmax", "loopkin fit"], ["--vmax", "0.22"]),
        (
            "panda",
            ["--transition", "none", "--vmax", "0.25"],
            ["impulse in jerk", "--transition", "--corner", "loopkin fit"],
            ["--transition", "clothoid", "--vmax", "0.14"],
        ),
    ],
)
def test_arms_no_base_helps_say_the_way_through(
    capsys: pytest.CaptureFixture[str], name: str, paper: list[str], words: list[str], way_through: list[str]
) -> None:
    """The Jaco2 (joint velocities) and the Panda (jerk impulses) cannot run the paper's loop at 0.25 m/s from any
    base (README, "Default bases"): solve exits 1 with one line naming the limit and the options that help; the
    way it names passes every check (exit 0). (The Panda's own defaults are that way, issue 23: the paper's
    settings are given explicitly.)"""
    code, out, err = run(capsys, "solve", "--arm", name, *paper)
    assert code == 1 and err.count("\n") == 1 and all(w in err for w in words), err
    code, out, err = run(capsys, "solve", "--arm", name, *way_through, "--json")
    assert code == 0 and json.loads(out)["passed"], err
