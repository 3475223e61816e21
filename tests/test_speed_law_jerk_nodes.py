"""The jerk-limited law holds its jerk limits at the end of every grid interval, as ``solve`` measures them.

s⃛ = (x″/2) ṡ steps at the law's nodes (x″ is constant per interval), and a time at a node belongs to the interval
after it, so a jerk that rises through an interval peaks at its limit from the left, which no check sample reaches.
Found on the UR5 along ``solve``'s default path with 5 rad/s³ on every joint: the law's final check (24 samples per
interval and the parabola peaks) found 1 − 2e-6 of the limit, and ``solve``'s check refused elbow_joint at 5.0002
rad/s³ (t = 1.5012 s); the true jerk there, by five-point differences of the arm's exact q̈ at 3 µs to 30 µs steps,
is 5.000196 (the law's own q⃛ = q′ s⃛ + 3 q″ ṡ s̈ + q‴ ṡ³: 5.000196), and 5.00065 at the node 0.13 ms later.

What is checked, and against what: the law's jerk at every node as the end of the interval before it, measured
independently of the law by ``solve``'s own joint jerk (one-sided differences of the arm's exact q̈, which never
straddle a node: :func:`loopkin.pipeline.joint_jerk`), is within the table to 1e-9 relative; and the CLI case that
was refused now passes ``solve``'s limit check (exit 0).
"""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import numpy as np
import pytest

from cli_run import run as cli  # the in-process CLI runner beside the tests
from loopkin import api
from loopkin.pipeline import joint_jerk
from loopkin.robots import load_arm
from loopkin.speedlaw import fastest_jerk, timed

#: The colleague's jerk limit on every UR5 joint [rad/s³].
JERK = 5.0
JOINTS = ("shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint", "wrist_1_joint", "wrist_2_joint", "wrist_3_joint")
#: Relative slack of a limit (solve's differences of q̈ err by ~1e-9 relative: loopkin.joint_motion.JERK_STEP).
EXCESS = 1e-9


def test_law_holds_jerk_at_the_end_of_every_interval() -> None:
    """solve's joint jerk at every node of the law (the limit from the left: the node ends the stencil's piece) is
    at most the limit × (1 + 1e-9); before the fix elbow_joint reached 1 + 1.36e-4 there."""
    ur5 = load_arm("ur5")
    table = dataclasses.replace(ur5.limits, jerk=np.full(ur5.limits.jerk.shape, JERK))
    plan = api.PlanRequest().trajectory()
    law = fastest_jerk(plan, ur5, limits=table)
    motion = timed(plan, law)
    nodes = law.times[1:-1]
    jerk = joint_jerk(motion, motion.sample(nodes), ur5).jerk
    worst = float(np.abs(jerk).max()) / JERK
    assert worst <= 1.0 + EXCESS, worst
    assert worst >= 0.99  # the limit binds at the nodes: the check is not vacuous


def test_solve_accepts_the_law_with_jerk_limits(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """The reported case: ``solve --speed-law fastest --arm ur5 --limits`` (5 rad/s³ on every joint) exited 1 on its
    own jerk check; it passes now."""
    limits = tmp_path / "jerk.toml"
    limits.write_text("".join(f"[joints.{name}]\njerk = {JERK}\n" for name in JOINTS))
    status, out, err = cli(capsys, "solve", "--speed-law", "fastest", "--json", "--arm", "ur5", "--limits", str(limits))
    assert status == 0, err
    assert json.loads(out)["passed"] is True
