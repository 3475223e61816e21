"""The Universal Robots UR3/UR5/UR10 closed form as an IK family (:class:`URClosedForm`): the tool pose with the
``fixed`` orientation, eight branches (K. Hawkins, 2013; the formulas and frames are in
:mod:`loopkin.arms.ur_kinematics`, the arm's own kinematics), solved along a path by :func:`solve_path_ur`.

The kinematics' public names are re-exported here (``from loopkin.ik.ur import ur_branches`` keeps working).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np
from numpy.typing import NDArray

from loopkin.arms.base import Arm
from loopkin.arms.ur_kinematics import (
    BRANCHES,
    CHUNK,
    JOINTS,
    MERGE_TOL,
    REACH_TOL,
    URBranches,
    URGeometry,
    branch_of,
    fk,
    ur_branches,
)
from loopkin.errors import BranchLost, UnknownBranch, UnreachablePoint
from loopkin.ik.family import AnalyticFamily, IKPath, PathPoints
from loopkin.ik.tasks import ToolTask
from loopkin.inputs import FloatArray

__all__ = [
    "BRANCHES",
    "CHUNK",
    "JOINTS",
    "MERGE_TOL",
    "REACH_TOL",
    "URBranches",
    "URClosedForm",
    "URGeometry",
    "branch_of",
    "fk",
    "solve_path_ur",
    "ur_branches",
]

_MERGE_NAMES = ("shoulder", "elbow", "wrist")
_MERGE_DETAIL = (
    "wrist centre on the shoulder cylinder ρ = d4, |sin φ| = {:.3g}",
    "elbow stretched or folded, |sin θ3| = {:.3g}",
    "wrist axes 4 and 6 aligned, |sin θ5| = {:.3g}",
)


def solve_path_ur(
    arm_name: str,
    geometry: URGeometry,
    rotation: Any,
    points_base: FloatArray,
    t: FloatArray,
    branch: str,
    points_world: FloatArray | None = None,
) -> FloatArray:
    """Joint positions (N, 6) [rad] of one ``branch`` along tool0 poses (``rotation`` (3, 3) or (N, 3, 3),
    ``points_base`` (N, 3) [m], both in base_link), angles continuous along the path, the first in [-π, π).

    Raises :class:`UnreachablePoint` or :class:`BranchLost` (the shoulder, elbow or wrist singularity) at the first
    sample where the branch fails. ``points_world`` only words the error.
    """
    if branch not in BRANCHES:
        raise UnknownBranch("branch", branch, BRANCHES)
    sol = ur_branches(geometry, rotation, points_base, only=branch)
    k_branch = 0
    q = sol.q[k_branch]
    unreachable: NDArray[np.bool_] = ~sol.reachable[k_branch]
    merged = sol.merge[:, k_branch] <= MERGE_TOL  # (3, N)
    undefined = ~np.isfinite(q).all(axis=1)  # only on a merge (sin θ5 = 0) or where unreachable
    bad = unreachable | merged.any(axis=0) | undefined
    if bad.any():
        k = int(np.flatnonzero(bad)[0])
        if unreachable[k] or not merged[:, k].any():
            point = (points_base if points_world is None else points_world)[k]
            distance = float(max(-sol.margin[k], 0.0))
            raise UnreachablePoint(arm=arm_name, sample=k, t=float(t[k]), point=point, distance=distance)
        which = int(np.flatnonzero(merged[:, k])[0])
        detail = f"{_MERGE_NAMES[which]} singularity: " + _MERGE_DETAIL[which].format(sol.merge[which, k_branch, k])
        raise BranchLost(arm=arm_name, branch=branch, sample=k, t=float(t[k]), detail=detail)
    # Continuous along the path: np.unwrap only where some step is more than π (mostly none; it costs ~0.1 µs/sample).
    angles = np.unwrap(q, axis=0) if q.shape[0] > 1 and np.abs(np.diff(q, axis=0)).max() > np.pi else q
    return np.asarray(angles - 2.0 * np.pi * np.floor((angles[0] + np.pi) / (2.0 * np.pi)), dtype=float)


class URClosedForm(AnalyticFamily):
    """The UR arms (``spec.analytic == "ur"``) with the ``fixed`` orientation: eight branches
    ``shoulder±_elbow±_wrist±``, the default the home's (:func:`branch_of`).

    Example
    -------
    >>> from loopkin.robots import load_arm
    >>> URClosedForm().supports(load_arm("ur5").spec, "fixed")
    True
    """

    modes = ("fixed",)
    other_modes_hint = " or orientation fixed"

    def solve(self, arm: Arm, task: ToolTask | None, points: PathPoints, branch: str) -> IKPath:
        assert task is not None
        geometry = URGeometry.from_model(arm.model, arm.spec.tool_frame)
        return IKPath(solve_path_ur(arm.name, geometry, task.rotation, points.base, points.t, branch, points.world))

    def task_branches(self, arm: Arm, task: ToolTask, points_base: FloatArray) -> Mapping[str, FloatArray]:
        sol = ur_branches(URGeometry.from_model(arm.model, arm.spec.tool_frame), task.rotation, points_base)
        return {name: sol.q[k] for k, name in enumerate(BRANCHES)}
