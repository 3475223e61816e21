"""Benchmark: real arms (example-robot-data), tool orientation held (``fixed``), on the paper's path (815 samples).

- ``UR5 chain``: the whole chain per sample (plan sampling, analytic UR IK, q̇/q̈ by the task Jacobian and its
  drift, RNEA; no checks) against the Pinocchio floor of the same calls (per sample one ``computeFrameJacobian``,
  one ``computeJointJacobiansTimeVariation`` + ``getFrameJacobianTimeVariation``, one ``rnea``), in the same run;
  then its stages one by one (plan sampling, the closed form for one branch, q̇/q̈, τ).
- ``UR5 warm numerical IK``: loopkin's task IK along the path (6-D, warm-started with the predictor) against Robotics
  Toolbox's C++ ``ik_LM`` on the same URDF (meshes stripped: RTB's xacro cannot resolve example-robot-data's
  ``package://`` paths; kinematics unchanged), full-pose mask, warm-started from its previous solution. Success is
  judged here: Pinocchio FK within 1e-10 m and 1e-9 rad of the target. Beside it the floor of its Pinocchio calls:
  one ``computeFrameJacobian`` per sample, times loopkin's evaluations per sample (Newton steps + 1).
- ``UR5 cold numerical IK``: 10 000 random reachable poses (joint-uniform in ±π, FK'd), each solved from the home
  configuration or the seeds nearest in pose of a table of random configurations (its own random stream, built
  once before the clock starts), then from random restarts while unsolved (``solve_task_cold``, as TRAC-IK);
  success: the solver's flag, Pinocchio FK of its q within 1e-10 m / 1e-9 rad, and within 5 ms; the median time per
  pose. Twice: the budget in wall time (as the issue states it), and in this thread's CPU time (``time.thread_time``:
  what a loaded machine does not eat; under load, wall time includes waiting for a core).
- ``UR5 analytic IK``: all 8 branches for the same 10 000 poses in one batched call, per pose.
- ``Panda 6-D``: loopkin's task IK (joint 3 held, the redundancy rule) along the path, per sample.

The warm rows are also timed in this thread's CPU time (``time.thread_time``): on a loaded machine a call longer than
a scheduler time slice (these take 10-40 ms) is preempted whatever the repeats, and wall time counts the wait.
"""

from __future__ import annotations

import re
import tempfile
import time
import warnings
from functools import partial
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin

from common import PAPER_DT, Row, paper_plan, ratio, time_interleaved
from loopkin.dynamics import rnea_torques
from loopkin.ik.general import SEED_COUNT, TOL_ORIENTATION, TOL_POSITION, cold_seeds, solve_task_cold, solve_task_path
from loopkin.ik.tasks import Orientation, make_task
from loopkin.ik.ur import URGeometry, solve_path_ur, ur_branches
from loopkin.joint_motion import task_joint_motion
from loopkin.pipeline import solve_arm, tool_task
from loopkin.robots import Arm, load_arm

COLD_POSES = 10_000
COLD_BUDGET = 5e-3  # [s] per pose


def _pose_errors(arm: Arm, q: Any, rotation: Any, targets: Any) -> tuple[Any, Any]:
    """(N,) position [m] and rotation [rad] errors of FK(q) against the targets (base frame)."""
    model, data, frame = arm.model, arm.model.createData(), arm.tool_frame_id
    R = np.broadcast_to(rotation, (len(targets), 3, 3))
    ep, eo = np.empty(len(targets)), np.empty(len(targets))
    for k, qk in enumerate(np.asarray(q, dtype=float)):
        pin.framesForwardKinematics(model, data, qk)
        ep[k] = np.linalg.norm(data.oMf[frame].translation - targets[k])
        eo[k] = np.linalg.norm(pin.log3(R[k].T @ data.oMf[frame].rotation))
    return ep, eo


def _floor(arm: Arm, q: Any, qd: Any, qdd: Any) -> None:
    model, data, frame = arm.model, arm.model.createData(), arm.tool_frame_id
    lwa = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
    for qi, vi, ai in zip(q, qd, qdd, strict=True):
        pin.computeFrameJacobian(model, data, qi, frame, lwa)
        pin.computeJointJacobiansTimeVariation(model, data, qi, vi)
        pin.getFrameJacobianTimeVariation(model, data, frame, lwa)
        pin.rnea(model, data, qi, vi, ai)


def _jacobians(arm: Arm, q: Any) -> None:
    """One ``computeFrameJacobian`` per sample (it places the frame too): the least an evaluation costs."""
    model, data, frame = arm.model, arm.model.createData(), arm.tool_frame_id
    lwa = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
    for qi in q:
        pin.computeFrameJacobian(model, data, qi, frame, lwa)


def _cpu_best(subjects: dict[str, Any], samples: int, repeats: int) -> dict[str, float]:
    """Best per-sample CPU time [µs] of this thread (``time.thread_time``) over ``repeats`` interleaved rounds: on a
    loaded machine wall time also counts the waits for a core, which a call longer than a time slice cannot avoid."""
    best = dict.fromkeys(subjects, float("inf"))
    for _ in range(repeats):
        for key, call in subjects.items():
            start = time.thread_time()
            call()
            best[key] = min(best[key], (time.thread_time() - start) / samples * 1e6)
    return best


def _cold(arm: Arm, poses: Any, home: Any, clock: Any) -> tuple[Any, Any, tuple[float, float]]:
    """Cold IK of every pose (4, 4) with a :data:`COLD_BUDGET` measured by ``clock``: (N,) times [s] by that clock,
    (N,) success (the solver's flag, FK of its q within the tolerances, in time), the worst FK errors of the
    successes ([m], [rad])."""
    data = arm.model.createData()
    count = len(poses)
    times = np.empty(count)
    flags = np.zeros(count, dtype=bool)
    q = np.empty((count, arm.model.nq))
    for k in range(count):
        task = make_task(arm.model, "fixed", poses[k, :3, :3], arm.spec.hold_order, home)
        start = clock()
        q[k], flags[k], *_ = solve_task_cold(
            arm.model, data, arm.tool_frame_id, task, poses[k, :3, 3], home, budget=COLD_BUDGET, seed=k, clock=clock
        )
        times[k] = clock() - start
    ep, eo = _pose_errors(arm, q, poses[:, :3, :3], poses[:, :3, 3])
    ok = flags & (ep <= TOL_POSITION) & (eo <= TOL_ORIENTATION) & (times <= COLD_BUDGET)
    return times, ok, (float(ep[ok].max(initial=0.0)), float(eo[ok].max(initial=0.0)))


def _rtb_ik_lm(arm: Arm) -> Any:
    try:
        import roboticstoolbox as rtb
    except ImportError:
        return None
    text = Path(arm.spec.urdf_path).read_text(encoding="utf-8")
    text = re.sub(r"<visual>.*?</visual>|<collision>.*?</collision>", "", text, flags=re.S)
    folder = Path(tempfile.mkdtemp(prefix="loopkin-rtb-"))
    path = folder / "ur5_no_meshes.urdf"
    path.write_text(text, encoding="utf-8")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        robot = rtb.Robot.URDF(str(path))
    ets = robot.ets(end=arm.spec.tool_frame)

    def solve(rotation: Any, targets: Any, q0: Any) -> Any:
        out = np.empty((len(targets), ets.n))
        pose = np.eye(4)
        pose[:3, :3] = rotation
        q = np.array(q0, dtype=float)
        for k, target in enumerate(targets):
            pose[:3, 3] = target
            q = ets.ik_LM(pose, q0=q, tol=1e-24, joint_limits=False).q
            out[k] = q
        return out

    return solve


def run(quick: bool) -> list[Row]:
    repeats = 3 if quick else 11
    plan = paper_plan()
    samples = plan.sample_uniform(PAPER_DT)
    n = len(samples)
    rows: list[Row] = []
    ur5 = load_arm("ur5")
    task = tool_task(plan, ur5, Orientation(), "fixed")
    targets = ur5.to_base(samples.position)
    home = np.array(ur5.spec.neutral)

    # 1. the whole chain against the floor
    sol = solve_arm(plan, samples, ur5, validate=False)
    m = sol.motion

    def chain() -> Any:
        return solve_arm(plan, plan.sample_uniform(PAPER_DT), ur5, validate=False, enforce_limits=False)

    # The chain and its floor take ~5 and ~3 ms a call: many repeats cost little and let the best of them find the
    # moments the shared machine left this process alone (with 11, one load burst could take every repeat).
    fast_repeats = 40 if quick else 300
    t = time_interleaved({"chain": chain, "floor": partial(_floor, ur5, m.q, m.qd, m.qdd)}, n, fast_repeats)
    rows.append(
        Row(
            "UR5 chain (fixed)",
            "Pinocchio floor (J, J̇, RNEA per sample)",
            None,
            t["floor"].best_us,
            None,
            t["floor"].median_us,
            n,
        )
    )
    chain_ratio = ratio(t["chain"].best_us, t["floor"].best_us)
    rows.append(
        Row(
            "UR5 chain (fixed)",
            "loopkin solve_arm, analytic IK, no checks",
            "Pinocchio floor",
            t["chain"].best_us,
            chain_ratio,
            t["chain"].median_us,
            n,
        )
    )
    data = ur5.model.createData()
    velocity, acceleration = samples.velocity @ ur5.base_rotation, samples.acceleration @ ur5.base_rotation
    geometry = URGeometry.from_model(ur5.model)
    branch = ur5.spec.default_branch
    stages = {
        "plan sampling (sample_uniform)": partial(plan.sample_uniform, PAPER_DT),
        "analytic IK, one branch (solve_path_ur)": partial(
            solve_path_ur, "ur5", geometry, task.rotation, targets, samples.t, branch
        ),
        "q̇, q̈ (task_joint_motion)": partial(
            task_joint_motion, ur5.model, data, ur5.tool_frame_id, task, samples.t, m.q, velocity, acceleration
        ),
        "τ (rnea_torques, 1 thread)": partial(rnea_torques, ur5.model, data, m.q, m.qd, m.qdd),
    }
    stage = time_interleaved(stages, n, fast_repeats)
    for name, timing in stage.items():
        rows.append(Row("UR5 chain (fixed)", f"of which {name}", None, timing.best_us, None, timing.median_us, n))

    # 2. warm numerical IK against RTB ik_LM
    ours = partial(solve_task_path, ur5.model, ur5.tool_frame_id, task, targets, home)
    subjects: dict[str, Any] = {"loopkin": lambda: ours().q, "jacobian": partial(_jacobians, ur5, m.q)}
    rtb = _rtb_ik_lm(ur5)
    if rtb is not None:
        subjects["rtb"] = partial(rtb, task.rotation, targets, home)
    t = time_interleaved(subjects, n, repeats)
    quality = {}
    for key in ("loopkin", "rtb") if rtb is not None else ("loopkin",):
        ep, eo = _pose_errors(ur5, t[key].result, task.rotation, targets)
        quality[key] = {
            "success_rate": float(np.mean((ep <= TOL_POSITION) & (eo <= TOL_ORIENTATION))),
            "max_error_m": float(ep.max()),
            "max_error_rad": float(eo.max()),
        }
    if rtb is not None:
        rows.append(
            Row(
                "UR5 warm numerical IK (6-D)",
                "RTB ik_LM, C++",
                None,
                t["rtb"].best_us,
                None,
                t["rtb"].median_us,
                n,
                quality["rtb"],
            )
        )
    rows.append(
        Row(
            "UR5 warm numerical IK (6-D)",
            "loopkin solve_task_path",
            "RTB ik_LM, C++" if rtb else None,
            t["loopkin"].best_us,
            ratio(t["loopkin"].best_us, t["rtb"].best_us) if rtb else None,
            t["loopkin"].median_us,
            n,
            quality["loopkin"],
        )
    )
    cpu = _cpu_best({key: subjects[key] for key in ("loopkin", "rtb") if key in subjects}, n, repeats)
    if rtb is not None:
        rows.append(
            Row(
                "UR5 warm numerical IK (6-D), CPU time",
                "RTB ik_LM, C++",
                None,
                cpu["rtb"],
                None,
                None,
                n,
                {"note": "this thread's CPU time (time.thread_time), best of the repeats"},
            )
        )
    rows.append(
        Row(
            "UR5 warm numerical IK (6-D), CPU time",
            "loopkin solve_task_path",
            "RTB ik_LM, C++" if rtb else None,
            cpu["loopkin"],
            ratio(cpu["loopkin"], cpu["rtb"]) if rtb else None,
            None,
            n,
        )
    )
    evaluations = float(np.mean(ours().iterations + 1))  # one Jacobian per Newton step, one at the start
    rows.append(
        Row(
            "UR5 warm numerical IK (6-D)",
            "Pinocchio floor: computeFrameJacobian × evaluations",
            None,
            t["jacobian"].best_us * evaluations,
            None,
            t["jacobian"].median_us * evaluations,
            n,
            {"note": f"{evaluations:.2f} evaluations/sample × {t['jacobian'].best_us:.2f} µs"},
        )
    )

    # 3. cold numerical IK and 4. batched analytic IK on random poses
    count = 1000 if quick else COLD_POSES
    rng = np.random.default_rng(0)
    q_random = rng.uniform(-np.pi, np.pi, (count, 6))
    poses = np.empty((count, 4, 4))
    for k, qk in enumerate(q_random):
        pin.framesForwardKinematics(ur5.model, data, qk)
        poses[k] = data.oMf[ur5.tool_frame_id].homogeneous
    start = time.perf_counter()
    cold_seeds(ur5.model, ur5.tool_frame_id, make_task(ur5.model, "fixed", np.eye(3), ur5.spec.hold_order, home))
    table_ms = (time.perf_counter() - start) * 1e3
    subject = f"loopkin solve_task_cold (home or nearest seeds, then restarts), {count} random poses"
    for label, clock in (("wall time", time.perf_counter), ("CPU time", time.thread_time)):
        times, ok, worst = _cold(ur5, poses, home, clock)
        median = float(np.median(times) * 1e6)
        note = (
            f"5 ms of {label}; median {median / 1e3:.3f} ms, p99 {np.quantile(times, 0.99) * 1e3:.2f} ms; seed "
            f"table ({SEED_COUNT} configurations) built once in {table_ms:.0f} ms, not counted"
        )
        rows.append(
            Row(
                "UR5 cold numerical IK (6-D)",
                f"{subject}, {label}",
                None,
                median,
                None,
                median,
                count,
                {"success_rate": float(ok.mean()), "max_error_m": worst[0], "max_error_rad": worst[1], "note": note},
            )
        )
    batched = time_interleaved(
        {"ur": partial(ur_branches, geometry, poses[:, :3, :3], poses[:, :3, 3])}, count, fast_repeats // 4
    )
    rows.append(
        Row(
            "UR5 analytic IK",
            "all 8 branches, batched",
            None,
            batched["ur"].best_us,
            None,
            batched["ur"].median_us,
            count,
            {"note": "per pose"},
        )
    )

    # 5. Panda 6-D along the path
    panda = load_arm("panda")
    panda_task = tool_task(plan, panda, Orientation(), "fixed")
    panda_targets = panda.to_base(samples.position)
    run_panda = partial(
        solve_task_path, panda.model, panda.tool_frame_id, panda_task, panda_targets, np.array(panda.spec.neutral)
    )
    t = time_interleaved({"panda": lambda: run_panda().q}, n, repeats)
    ep, eo = _pose_errors(panda, t["panda"].result, panda_task.rotation, panda_targets)
    cpu = _cpu_best({"panda": run_panda}, n, repeats)
    rows.append(
        Row(
            "Panda warm numerical IK (6-D)",
            "loopkin solve_task_path (joint 3 held)",
            None,
            t["panda"].best_us,
            None,
            t["panda"].median_us,
            n,
            {
                "success_rate": float(np.mean((ep <= TOL_POSITION) & (eo <= TOL_ORIENTATION))),
                "max_error_m": float(ep.max()),
                "note": f"CPU time {cpu['panda']:.1f} µs/sample",
            },
        )
    )
    return rows
