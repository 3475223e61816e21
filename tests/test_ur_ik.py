"""The UR closed form against Pinocchio: the URDF ↔ DH mapping, FK of every branch, numerical IK landing on
branches, the three singularities, the batched and per-pose results."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from loopkin.arms.erd import urdf_path
from loopkin.errors import BranchLost, UnknownBranch, UnreachablePoint
from loopkin.ik.general import solve_task
from loopkin.ik.tasks import make_task
from loopkin.ik.ur import BRANCHES, URGeometry, branch_of, fk, solve_path_ur, ur_branches
from loopkin.robots import Arm, load_arm

UR_NAMES = ("ur3", "ur5", "ur10")
#: FK of a closed-form solution: round-off through a dozen trigonometric steps on O(1 m) links.
FK_ATOL = 1e-12  # [m] and rotation-matrix entries


@pytest.fixture(scope="module")
def urs() -> dict[str, Arm]:
    return {name: load_arm(name) for name in UR_NAMES}


def _poses(arm: Arm, q: np.ndarray) -> np.ndarray:
    data = arm.model.createData()
    out = np.empty((len(q), 4, 4))
    for i, qi in enumerate(q):
        pin.framesForwardKinematics(arm.model, data, qi)
        out[i] = data.oMf[arm.tool_frame_id].homogeneous
    return out


def _wrap(a: np.ndarray) -> np.ndarray:
    return (a + np.pi) % (2 * np.pi) - np.pi


@pytest.mark.parametrize("name", UR_NAMES)
def test_urdf_is_rz_pi_times_dh(urs: dict[str, Arm], name: str) -> None:
    """base_link_T_tool0(q) = Rz(π) T_DH(q) with q_URDF = q_DH: on the loaded (quarter-turn-snapped) model to
    1e-12; on the raw URDF to 3e-11 (it writes π/2 as 1.570796325)."""
    arm = urs[name]
    g = URGeometry.from_model(arm.model)
    q = np.random.default_rng(3).uniform(-np.pi, np.pi, (200, 6))
    np.testing.assert_allclose(fk(g, q), _poses(arm, q), atol=FK_ATOL)
    raw = pin.buildModelFromUrdf(str(urdf_path(f"UR{name[2:]}Loader")[0]))
    data = raw.createData()
    tool = raw.getFrameId("tool0")
    for qi, T in zip(q[:20], fk(g, q[:20]), strict=True):
        pin.framesForwardKinematics(raw, data, qi)
        np.testing.assert_allclose(data.oMf[tool].homogeneous, T, atol=3e-11)


@pytest.mark.parametrize("name", UR_NAMES)
def test_every_branch_reaches_the_pose(urs: dict[str, Arm], name: str) -> None:
    """2000 joint-uniform poses: every finite branch's FK is the pose (1e-12); the configuration they came from is
    one of the eight (1e-8 rad; a pose within 1e-6 of a singularity may lose digits, none of these is)."""
    arm = urs[name]
    g = URGeometry.from_model(arm.model)
    q = np.random.default_rng(4).uniform(-np.pi, np.pi, (2000, 6))
    T = _poses(arm, q)
    sol = ur_branches(g, T[:, :3, :3], T[:, :3, 3])
    assert sol.q.shape == (8, 2000, 6)
    finite = np.isfinite(sol.q).all(axis=2)
    # Each pose has at least its own branch and that branch's wrist flip (θ4 + π, -θ5, θ6 + π); the other
    # shoulder/elbow combinations can be out of reach.
    assert np.all(finite.sum(axis=0) >= 2)
    for b in range(8):
        idx = np.flatnonzero(finite[b])[::10]
        np.testing.assert_allclose(_poses(arm, sol.q[b, idx]), T[idx], atol=FK_ATOL)
    d = np.nanmin(np.abs(_wrap(sol.q - q[None])).max(axis=2), axis=0)
    assert np.all(d <= 1e-8)


def test_batched_equals_per_pose(urs: dict[str, Arm]) -> None:
    arm = urs["ur5"]
    g = URGeometry.from_model(arm.model)
    q = np.random.default_rng(5).uniform(-np.pi, np.pi, (50, 6))
    T = _poses(arm, q)
    batch = ur_branches(g, T[:, :3, :3], T[:, :3, 3]).q
    one = np.stack([ur_branches(g, Ti[:3, :3], Ti[:3, 3]).q[:, 0] for Ti in T], axis=1)
    np.testing.assert_array_equal(np.isnan(batch), np.isnan(one))
    np.testing.assert_allclose(batch, one, atol=1e-15, equal_nan=True)


def test_numerical_ik_lands_on_a_branch(urs: dict[str, Arm]) -> None:
    """Numerical IK (fixed task, cold from the home) on 30 poses near the home: each solution is an analytic
    branch to 1e-9 rad (the IK stops at 1e-10 m / 1e-9 rad; σ_min of J ≥ 0.1 there)."""
    arm = urs["ur5"]
    g = URGeometry.from_model(arm.model)
    home = np.array(arm.spec.neutral)
    rng = np.random.default_rng(6)
    q = home + rng.uniform(-0.4, 0.4, (30, 6))
    T = _poses(arm, q)
    data = arm.model.createData()
    for Ti in T:
        task = make_task(arm.model, "fixed", Ti[:3, :3], arm.spec.hold_order, home)
        qn, ok, *_ = solve_task(arm.model, data, arm.tool_frame_id, task, Ti[:3, 3], home)
        assert ok
        branches = ur_branches(g, Ti[:3, :3], Ti[:3, 3]).q[:, 0]
        assert np.nanmin(np.abs(_wrap(branches - qn)).max(axis=1)) <= 1e-9


def test_home_branch_is_the_default(urs: dict[str, Arm]) -> None:
    for arm in urs.values():
        g = URGeometry.from_model(arm.model)
        assert arm.spec.default_branch == branch_of(g, arm.spec.neutral)
        assert set(arm.spec.branches) == set(BRANCHES)


def _path_through(g: URGeometry, q_mid: np.ndarray, joint: int, span: float) -> tuple[np.ndarray, np.ndarray]:
    """Poses along a sweep of one joint through ``q_mid``: (rotations (N, 3, 3), positions (N, 3))."""
    sweep = np.repeat(q_mid[None], 41, axis=0)
    sweep[:, joint] += np.linspace(-span, span, 41)
    T = fk(g, sweep)
    return T[:, :3, :3], T[:, :3, 3]


@pytest.mark.parametrize(("joint", "value", "which"), [(4, 0.0, "wrist"), (2, 0.0, "elbow")])
def test_singularities_lose_the_branch(urs: dict[str, Arm], joint: int, value: float, which: str) -> None:
    """A path through θ5 = 0 (wrist) or θ3 = 0 (elbow stretched): BranchLost at the sample on it, naming it."""
    g = URGeometry.from_model(urs["ur5"].model)
    q_mid = np.array([0.3, -1.2, 1.4, -1.7, -1.2, 0.4])
    q_mid[joint] = value
    R, p = _path_through(g, q_mid, joint, 0.2)
    branch = branch_of(g, np.where(np.arange(6) == joint, value - 0.2, q_mid))
    with pytest.raises(BranchLost, match=which) as info:
        solve_path_ur("ur5", g, R, p, np.arange(41) * 0.01, branch)
    assert info.value.sample == 20


def test_exact_wrist_singularity_is_a_lost_branch_not_out_of_reach(urs: dict[str, Arm]) -> None:
    """Poses with θ5 = 0 or π exactly (axes 4 and 6 parallel, only θ4 + θ6 defined): every wrist branch that passes
    the shoulder test is reported reachable with |sin θ5| ≤ MERGE_TOL, and a path on it raises BranchLost naming the
    wrist — never UnreachablePoint (the closed form's θ6 and θ234 are 0/0 there)."""
    from loopkin.ik.ur import MERGE_TOL

    g = URGeometry.from_model(urs["ur5"].model)
    rng = np.random.default_rng(8)
    q = rng.uniform(-np.pi, np.pi, (10, 6))
    q[:, 2] = rng.uniform(0.5, 2.5, 10) * rng.choice([-1, 1], 10)  # elbow well away from stretched or folded
    q[:5, 4], q[5:, 4] = 0.0, np.pi
    T = fk(g, q)
    for Tk, qk in zip(T, q, strict=True):
        branch = branch_of(g, np.where(np.arange(6) == 4, qk[4] + 0.1, qk))  # a branch that is there nearby
        k = BRANCHES.index(branch)
        sol = ur_branches(g, Tk[:3, :3], Tk[:3, 3])
        assert sol.reachable[k, 0]
        assert sol.merge[2, k, 0] <= MERGE_TOL
        with pytest.raises(BranchLost, match="wrist"):
            solve_path_ur("ur5", g, Tk[:3, :3], Tk[None, :3, 3], np.zeros(1), branch)


def test_shoulder_singularity_and_reach(urs: dict[str, Arm]) -> None:
    """Wrist centre on the cylinder ρ = d4 around the base axis: BranchLost (shoulder); inside it or beyond the
    reach: UnreachablePoint with the distance."""
    g = URGeometry.from_model(urs["ur5"].model)
    down = np.diag([-1.0, 1.0, -1.0])  # DH-frame tool z down after the Rz(π) flip
    t = np.zeros(1)
    # p05 = p - d6 z: with z down, p05 = p + (0, 0, d6); ρ05 = |p_xy|.
    on_cylinder = np.array([[g.d4, 0.0, 0.3]])
    with pytest.raises(BranchLost, match="shoulder"):
        solve_path_ur("ur5", g, down, on_cylinder, t, BRANCHES[0])
    with pytest.raises(UnreachablePoint):
        solve_path_ur("ur5", g, down, np.array([[0.5 * g.d4, 0.0, 0.3]]), t, BRANCHES[0])
    with pytest.raises(UnreachablePoint) as far:
        solve_path_ur("ur5", g, down, np.array([[2.0, 0.0, 0.3]]), t, BRANCHES[0])
    assert far.value.distance > 0.5
    with pytest.raises(UnknownBranch):
        solve_path_ur("ur5", g, down, on_cylinder, t, "lefty")


def test_cold_numerical_ik_with_restarts_lands_on_a_branch(urs: dict[str, Arm]) -> None:
    """solve_task_cold on 20 joint-uniform poses (no analytic seed; 1 s budget each so load cannot fail it): every
    pose solved, and each solution is an analytic branch to 1e-9 rad."""
    from loopkin.ik.general import solve_task_cold

    arm = urs["ur5"]
    g = URGeometry.from_model(arm.model)
    home = np.array(arm.spec.neutral)
    q = np.random.default_rng(7).uniform(-np.pi, np.pi, (20, 6))
    data = arm.model.createData()
    for k, Ti in enumerate(_poses(arm, q)):
        task = make_task(arm.model, "fixed", Ti[:3, :3], arm.spec.hold_order, home)
        qn, ok, *_ = solve_task_cold(arm.model, data, arm.tool_frame_id, task, Ti[:3, 3], home, budget=1.0, seed=k)
        assert ok
        branches = ur_branches(g, Ti[:3, :3], Ti[:3, 3]).q[:, 0]
        assert np.nanmin(np.abs(_wrap(branches - qn)).max(axis=1)) <= 1e-9
