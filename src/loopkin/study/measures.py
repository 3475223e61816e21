"""Tracking measures of one simulated run against the planned path's geometry."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from loopkin.crosschecks import tool_positions
from loopkin.geometry import polyline_distance
from loopkin.inputs import FloatArray
from loopkin.paths.plan import Plan
from loopkin.robots import Arm
from loopkin.study.simulate import Motion, Reference

#: Nearest polyline vertices whose two adjacent segments are searched for the closest point.
NEIGHBOURS = 4


def distance_to_polyline(points: FloatArray, vertices: FloatArray) -> FloatArray:
    """(N,) distance [m] from each of ``points`` (N, 3) to the densely sampled path ``vertices`` (V, 3):
    :func:`loopkin.geometry.polyline_distance` on the segments next to the :data:`NEIGHBOURS` nearest vertices."""
    return polyline_distance(points, vertices, near=NEIGHBOURS)


@dataclass(frozen=True)
class TrackingMeasures:
    """One run's tracking measures, lengths in [m]:

    ``path_max`` / ``path_rms``: largest / RMS (over the step times) distance from the simulated tool position to
    the planned path's geometry; ``same_time_max``: largest distance to the planned point at the same time;
    ``miss_M1`` / ``miss_M2``: closest approach of the simulated tool path to M around the first / second pass
    (before / after the middle of the loop); ``loop_contour``: largest distance from the tool, between the two
    planned passes through M, to the planned loop M→T1→arc→T2→M; ``torque_ratio``: largest |u_j| / effort limit_j
    over joints and time, ``torque_joint`` the joint where it occurs."""

    path_max: float
    path_rms: float
    same_time_max: float
    miss_M1: float
    miss_M2: float
    loop_contour: float
    torque_ratio: float
    torque_joint: str


def simulated_tool(arm: Arm, motion: Motion) -> FloatArray:
    """(S, 3) tool positions [m] in the world frame by forward kinematics of the simulated link positions."""
    model = arm.model
    return arm.to_world(tool_positions(model, model.createData(), arm.tool_frame_id, motion.q))


def step_rows(ref: Reference) -> FloatArray:
    """Indices into the reference's stage grid of the simulation's logged rows (start of run, end of each step)."""
    g = ref.grid
    rows = [0]
    for k, n in enumerate(g.steps):
        rows.extend(g.start[k] + 2 * np.arange(1, n + 1))
    return np.asarray(rows)


def measure(plan: Plan, arm: Arm, ref: Reference, motion: Motion) -> TrackingMeasures:
    """All :class:`TrackingMeasures` of ``motion`` following ``ref`` (the plan ``plan``; its first corner is the
    loop measured: M its point, t_M1 and t_M2 its first and last passage)."""
    tool = simulated_tool(arm, motion)
    path = ref.position
    d_path = distance_to_polyline(tool, path)
    planned_now = ref.position[step_rows(ref)]
    loop = plan.corners[0]
    M = np.asarray(loop.point, dtype=float)
    t_M1, t_M2 = loop.passages[0], loop.passages[-1]
    middle = 0.5 * (t_M1 + t_M2)
    first = motion.t <= middle
    miss = [float(distance_to_polyline(M[None, :], tool[part])[0]) for part in (first, ~first)]
    in_loop_ref = (ref.grid.t >= t_M1) & (ref.grid.t <= t_M2)
    in_loop = (motion.t >= t_M1) & (motion.t <= t_M2)
    contour = distance_to_polyline(tool[in_loop], path[in_loop_ref])
    effort = arm.limits.effort
    ratio = np.abs(motion.u).max(axis=0) / effort
    j = int(np.argmax(ratio))
    return TrackingMeasures(
        path_max=float(d_path.max()),
        path_rms=float(np.sqrt(np.mean(d_path**2))),
        same_time_max=float(np.linalg.norm(tool - planned_now, axis=1).max()),
        miss_M1=miss[0],
        miss_M2=miss[1],
        loop_contour=float(contour.max()) if contour.size else float("nan"),
        torque_ratio=float(ratio[j]),
        torque_joint=arm.joint_names[j],
    )
