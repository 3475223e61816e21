"""Inverse kinematics: closed-form per arm (:mod:`loopkin.ik.analytic`) and a numerical reference
(:mod:`loopkin.ik.numerical`)."""

from loopkin.ik.analytic import (
    COND_LIMIT,
    MERGE_TOL,
    REACH_TOL,
    IKBranches,
    ik_branches,
    position_jacobian,
    solve_path,
    solve_path_conditioned,
    wrap_angle,
)
from loopkin.ik.numerical import IKPathResult, solve_dls, solve_dls_path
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
