"""A held corner speed under jerk limits (:mod:`loopkin.speedlaw.jerk`): refused before the LP where V³ |q‴| on
the held stretch exceeds a jerk limit (:func:`check_held`), and the error naming the binding joint when the LP finds
no motion that reaches and leaves V (:func:`unreached`)."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from loopkin.errors import InvalidInput
from loopkin.inputs import FloatArray
from loopkin.limits import JointLimits
from loopkin.speedlaw.hold import CornerHold
from loopkin.speedlaw.jerk_check import JerkRows
from loopkin.speedlaw.jerk_lp import WarmLP
from loopkin.speedlaw.report import SpeedLawInfeasible


def check_held(
    held: CornerHold, jr: JerkRows, table: JointLimits, jerk_j: NDArray[np.intp], steady: NDArray[np.bool_]
) -> None:
    """Refuse a corner speed whose jerk on the held stretches, V³ |q‴| (x′ = x″ = 0 there), exceeds a limit."""
    if not steady.any():
        return
    v = held.speed
    dddq = np.abs(jr.dddq[steady][:, jerk_j])
    with np.errstate(divide="ignore"):
        allowed = np.cbrt(table.jerk[jerk_j][None, :] / dddq)
    p, j = np.unravel_index(int(np.argmin(allowed)), allowed.shape)
    best = float(allowed[p, j])
    if v > best:
        name = table.names[int(jerk_j[j])]
        raise InvalidInput(
            "corner_speed",
            f"{v:g} m/s is above what {name} jerk limit {table.jerk[jerk_j[j]]:.6g} "
            f"[rad/s³ or m/s³] allows on the held stretch at s = {float(jr.path.s[steady][p]):.6g} m "
            f"({best:.6g} m/s)",
            f"corner_speed <= {best:.6g} m/s",
        )


def unreached(
    held: CornerHold,
    lp: WarmLP,
    blocks: list[NDArray[np.int32]],
    bound: FloatArray,
    table: JointLimits,
    jerk_j: NDArray[np.intp],
    cost: FloatArray,
) -> SpeedLawInfeasible:
    """The error for a corner speed the jerk-limited law cannot reach or leave (the LP has no solution): the joint
    whose jerk rows alone (every other joint's jerk rows lifted) still leave no solution binds; else all of them
    together do. ``bound`` the jerk rows' bounds of the failed solve (one block per joint, in order)."""
    v = held.speed
    corner = held.stretches[0][1]
    parts = np.split(bound, np.cumsum([b.size for b in blocks])[:-1])
    binding: list[int] = []
    for q in range(len(blocks)):
        for o, (rows_o, b) in enumerate(zip(blocks, parts, strict=True)):
            on = o == q
            lp.bounds(rows_o, -b if on else np.full(b.size, -np.inf), b if on else np.full(b.size, np.inf))
        if lp.solve(cost) is None:
            binding.append(q)
            break
    for rows_o, b in zip(blocks, parts, strict=True):  # the model as it was
        lp.bounds(rows_o, -b, b)
    if binding:
        j = int(jerk_j[binding[0]])
        joint, limit = table.names[j], float(table.jerk[j])
        what = f"{joint} jerk limit {limit:.6g} [rad/s³ or m/s³] binds"
    else:
        j = int(jerk_j[int(np.argmin(table.jerk[jerk_j]))])
        joint, limit = "all", float(table.jerk[j])
        what = "the jerk limits of several joints together bind"
    return SpeedLawInfeasible(
        f"corner_speed: the jerk-limited law finds no motion that reaches and leaves {v:g} m/s within the jerk "
        f"limits near the corner at s = {corner:.6g} m ({what}); lower corner_speed or corner_hold",
        joint=joint,
        quantity="jerk",
        limit=limit,
        s=corner,
        parameter="corner_speed",
    )
