"""The IK stage is found in a registry by the arm: a toy closed-form arm registered from the tests folder
(:mod:`toy_arm`) is solved through the same ``solve_arm`` as every shipped arm."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest

from loopkin.arms.registry import arm_from_spec
from loopkin.crosschecks import tool_positions
from loopkin.errors import InvalidInput
from loopkin.ik import registry
from loopkin.ik.analytic import PaperClosedForm
from loopkin.ik.family import NumericalIK
from loopkin.ik.ur import URClosedForm
from loopkin.pipeline import ArmSolution, solve_arm
from loopkin.robots import Arm, load_arm
from toy_arm import FAMILY, ToyCylindrical, toy_spec


@pytest.fixture(scope="module")
def toy(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Arm]:
    """The toy arm, its family registered for the module (and removed after)."""
    registry.register(FAMILY, ToyCylindrical())
    try:
        yield arm_from_spec(toy_spec(Path(tmp_path_factory.mktemp("toy"))))
    finally:
        del registry.FAMILIES[FAMILY]


@pytest.fixture(scope="module")
def paper_path(paper_plan, paper_samples):  # type: ignore[no-untyped-def]
    """The paper's plan and its samples every 1 ms (conftest's session fixtures)."""
    return paper_plan, paper_samples


def _solve(toy: Arm, paper_path, **kwargs) -> ArmSolution:  # type: ignore[no-untyped-def]
    plan, samples = paper_path
    return solve_arm(plan, samples, toy, **kwargs)


def test_the_registry_finds_each_family_by_the_arm() -> None:
    assert isinstance(registry.path_ik(load_arm("scara"), "free", None), PaperClosedForm)
    assert isinstance(registry.path_ik(load_arm("ur5"), "fixed", None), URClosedForm)
    assert isinstance(registry.path_ik(load_arm("ur5"), "axis", None), NumericalIK)
    assert isinstance(registry.path_ik(load_arm("panda"), "fixed", None), NumericalIK)
    with pytest.raises(InvalidInput, match="ur5 has no closed-form IK for orientation 'axis'"):
        registry.path_ik(load_arm("ur5"), "axis", "analytic")


def test_toy_family_solves_the_paper_corner(toy: Arm, paper_path) -> None:  # type: ignore[no-untyped-def]
    """Through solve_arm: the toy's closed form is chosen, FK(IK(x)) = x on every sample (1e-12 m: the closed form
    is exact to round-off of O(1 m) coordinates) and every cross-check passes (among them the numerical IK landing
    on a toy branch, warm and cold, within 1e-9)."""
    sol = _solve(toy, paper_path)
    assert sol.ik == "analytic" and sol.branch == "front"
    assert sol.passed, [c for c in sol.checks if not c.passed]
    names = {c.name for c in sol.checks}
    assert {"fk_position", "numerical_ik_warm", "numerical_ik_cold", "fd_qd", "rnea_crba"} <= names
    target = toy.to_base(sol.samples.position)
    fk = tool_positions(toy.model, toy.model.createData(), toy.tool_frame_id, sol.motion.q)
    np.testing.assert_allclose(fk, target, rtol=0, atol=1e-12)  # [m]
    # The closed form itself, written out: θ = atan2(y, x), d = z - H, r = ρ.
    np.testing.assert_allclose(sol.motion.q[:, 2], np.hypot(target[:, 0], target[:, 1]), rtol=0, atol=1e-15)


def test_toy_family_agrees_with_the_numerical_ik(toy: Arm, paper_path) -> None:  # type: ignore[no-untyped-def]
    """The numerical IK along the same path lands on the toy's front branch: |Δq| ≤ 1e-9 rad or m (its stopping
    tolerance is 1e-10 m at a radius ≈ 0.5 m, so ~2e-10 rad; measured 2e-12), and q̇, q̈ agree to 1e-9 of their
    peaks (measured 8e-13)."""
    analytic = _solve(toy, paper_path)
    numerical = _solve(toy, paper_path, ik="numerical")
    assert numerical.ik == "numerical" and numerical.passed
    np.testing.assert_allclose(numerical.motion.q, analytic.motion.q, rtol=0, atol=1e-9)
    for got, want in ((numerical.motion.qd, analytic.motion.qd), (numerical.motion.qdd, analytic.motion.qdd)):
        np.testing.assert_allclose(got, want, rtol=0, atol=1e-9 * np.abs(want).max())


def test_toy_back_branch(toy: Arm, paper_path) -> None:  # type: ignore[no-untyped-def]
    """The other branch reaches the same points (FK within 1e-12 m) with the slide reversed (r < 0)."""
    back = _solve(toy, paper_path, branch="back", enforce_limits=False)
    front = _solve(toy, paper_path)
    assert back.passed, [c for c in back.checks if not c.passed]
    assert (back.motion.q[:, 2] < 0).all() and (front.motion.q[:, 2] > 0).all()
    fk = tool_positions(toy.model, toy.model.createData(), toy.tool_frame_id, back.motion.q)
    np.testing.assert_allclose(fk, toy.to_base(back.samples.position), rtol=0, atol=1e-12)


def test_without_its_family_the_toy_arm_is_solved_numerically(toy: Arm, paper_path) -> None:  # type: ignore[no-untyped-def]
    family = registry.FAMILIES.pop(FAMILY)
    try:
        sol = _solve(toy, paper_path)
        assert sol.ik == "numerical"
        with pytest.raises(InvalidInput, match="no closed-form IK"):
            _solve(toy, paper_path, ik="analytic")
    finally:
        registry.register(FAMILY, family)


class _Shifted(ToyCylindrical):
    """The toy closed form with its lift off by 1 µm on the front branch: a wrong answer the checks must catch."""

    def task_branches(self, arm, task, points_base):  # type: ignore[no-untyped-def]
        out = dict(super().task_branches(arm, task, points_base))
        out["front"] = out["front"] + np.array([0.0, 1e-6, 0.0])
        return out


def test_a_wrong_closed_form_fails_its_checks(toy: Arm, paper_path) -> None:  # type: ignore[no-untyped-def]
    """Mutation: 1e-6 m off in the lift fails FK (tolerance 1e-12 m) and both numerical-IK checks (1e-9)."""
    family = registry.FAMILIES[FAMILY]
    registry.register(FAMILY, _Shifted())
    try:
        sol = _solve(toy, paper_path, enforce_limits=False)
    finally:
        registry.register(FAMILY, family)
    failed = {c.name for c in sol.checks if not c.passed}
    assert {"fk_position", "numerical_ik_warm", "numerical_ik_cold"} <= failed


def test_old_import_paths_still_work() -> None:
    """The names that moved keep their old import paths (README and callers): the same objects."""
    from loopkin import enforce, errors, joint_motion
    from loopkin.arms import registry as arms_registry
    from loopkin.arms import ur_kinematics
    from loopkin.arms.urdf import load_urdf_arm
    from loopkin.ik import cold, seeds
    from loopkin.ik.general import SEED_COUNT, ColdSeeds, cold_seeds, solve_task_cold
    from loopkin.ik.ur import BRANCHES, URGeometry, branch_of, ur_branches
    from loopkin.pipeline import IKNotConverged, JointJerk, check_limits
    from loopkin.robots import load_arm as front_door_load_arm
    from loopkin.robots import load_urdf_arm as front_door_load_urdf_arm

    assert check_limits is enforce.enforce_joint_limits
    assert IKNotConverged is errors.IKNotConverged and JointJerk is joint_motion.JointJerk
    assert solve_task_cold is cold.solve_task_cold and cold_seeds is seeds.cold_seeds
    assert ColdSeeds is seeds.ColdSeeds and SEED_COUNT == seeds.SEED_COUNT
    assert ur_branches is ur_kinematics.ur_branches and branch_of is ur_kinematics.branch_of
    assert BRANCHES == ur_kinematics.BRANCHES and URGeometry is ur_kinematics.URGeometry
    assert front_door_load_arm is arms_registry.load_arm and front_door_load_urdf_arm is load_urdf_arm
