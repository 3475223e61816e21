"""Inverse kinematics: the IK stage as objects (:mod:`loopkin.ik.family`), the closed-form families found by the arm
(:mod:`loopkin.ik.registry`: the paper's arms in :mod:`loopkin.ik.analytic`, the UR arms in :mod:`loopkin.ik.ur`),
the numerical IK on tool tasks (:mod:`loopkin.ik.tasks`, :mod:`loopkin.ik.general`, :mod:`loopkin.ik.cold`) and the
position-only DLS reference (:mod:`loopkin.ik.numerical`)."""

from loopkin.ik.analytic import (
    COND_LIMIT,
    IKBranches,
    ik_branches,
    position_jacobian,
    solve_path,
    solve_path_conditioned,
    wrap_angle,
)
from loopkin.ik.numerical import IKPathResult, solve_dls, solve_dls_path
from loopkin.ik.paper_forms import MERGE_TOL, REACH_TOL
from loopkin.linalg3 import condition_numbers

__all__ = [
    "COND_LIMIT",
    "MERGE_TOL",
    "REACH_TOL",
    "IKBranches",
    "IKPathResult",
    "condition_numbers",
    "ik_branches",
    "position_jacobian",
    "solve_dls",
    "solve_dls_path",
    "solve_path",
    "solve_path_conditioned",
    "wrap_angle",
]
