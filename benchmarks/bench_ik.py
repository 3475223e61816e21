"""Benchmark 2: numerical IK along the paper's path (815 targets, dt = 1 ms), warm-started, to 1e-10 m, per arm.

Every solver gets the very same targets (the tool positions in the arm's base frame), starts the first sample from
the arm's neutral pose and every later one from its own previous solution. Success is judged here, not by the
solvers' flags: Pinocchio's FK of each returned q must lie within 1e-10 m of its target.

- loopkin: ``solve_dls_path`` (damped least squares on Pinocchio's Jacobian), as is and with its linear predictor.
- Robotics Toolbox for Python, loading the same URDF (``rtb.Robot.URDF``), on the ETS from the base to the "tool"
  link: ``ikine_LM`` (the Python solver the issue names) and ``ik_LM`` (its compiled C++ twin). Position-only mask,
  ``tol`` = ½ (1e-10 m)² on its residual E = ½ eᵀ W e, joint limits off (loopkin's DLS ignores them too), other
  options at their defaults.
- IKPy (``Chain.from_urdf_file`` on the same URDF, SciPy ``least_squares``): its defaults stop near 1e-8 m (SciPy's
  gtol), so ``gtol`` = 1e-11 is passed, the loosest setting that reaches 1e-10 m on every sample of all three arms.
"""

from __future__ import annotations

import warnings
from collections.abc import Callable
from functools import partial
from typing import Any

import numpy as np
import pinocchio as pin

from common import PAPER_DT, Row, paper_plan, ratio, time_interleaved
from loopkin.ik.numerical import solve_dls_path
from loopkin.robots import ARM_NAMES, Arm, load_arm

TOL = 1e-10  # [m]
RTB_TOL = 0.5 * TOL**2  # RTB stops on E = ½ |e|² [m²]
IKPY_GTOL = 1e-11
POSITION_ONLY = np.array([1.0, 1.0, 1.0, 0.0, 0.0, 0.0])
WARMUP_SAMPLES = 20  # the slow peers warm up on the first samples only


def fk_errors(arm: Arm, q: Any, targets: Any) -> Any:
    """(N,) |FK(q) - target| [m] by Pinocchio, the one judge of every solver."""
    model, data, frame = arm.model, arm.model.createData(), arm.tool_frame_id
    out = np.empty(len(targets))
    for k, (qk, target) in enumerate(zip(np.asarray(q, dtype=float), targets, strict=True)):
        pin.framesForwardKinematics(model, data, qk)
        out[k] = np.linalg.norm(data.oMf[frame].translation - target)
    return out


def _rtb_solver(arm: Arm, method: str) -> Callable[[Any, Any], Any] | None:
    try:
        import roboticstoolbox as rtb
    except ImportError:
        return None
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # Robot.URDF() is deprecated in RTB 1.5 in favour of a subclass
        robot = rtb.Robot.URDF(str(arm.spec.urdf_path))
    ets = robot.ets(end=arm.spec.tool_frame)
    solve = getattr(ets, method)

    def path(targets: Any, q0: Any) -> Any:
        out = np.empty((len(targets), ets.n))
        pose = np.eye(4)
        q = np.array(q0, dtype=float)
        for k, target in enumerate(targets):
            pose[:3, 3] = target
            q = solve(pose, q0=q, tol=RTB_TOL, mask=POSITION_ONLY, joint_limits=False).q
            out[k] = q
        return out

    return path


def _ikpy_solver(arm: Arm) -> Callable[[Any, Any], Any] | None:
    try:
        import ikpy.chain
    except ImportError:
        return None
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        chain = ikpy.chain.Chain.from_urdf_file(
            str(arm.spec.urdf_path), base_elements=["base_link"], active_links_mask=[False, True, True, True, False]
        )
    active = np.flatnonzero(chain.active_links_mask)

    def path(targets: Any, q0: Any) -> Any:
        out = np.empty((len(targets), active.size))
        full = np.zeros(len(chain.links))
        full[active] = q0
        options = {"gtol": IKPY_GTOL}
        for k, target in enumerate(targets):
            full = chain.inverse_kinematics(target, initial_position=full, optimizer_kwargs=options)
            out[k] = full[active]
        return out

    return path


def _loopkin(arm: Arm, targets: Any, q0: Any, predict: bool) -> Any:
    return solve_dls_path(arm, targets, q0, tol=TOL, predict=predict).q


def run(quick: bool) -> list[Row]:
    fast_repeats, peer_repeats = (5, 1) if quick else (31, 3)
    samples = paper_plan().sample_uniform(PAPER_DT)
    rows: list[Row] = []
    for name in ARM_NAMES:
        arm = load_arm(name)
        targets = arm.to_base(samples.position)
        neutral = np.array(arm.spec.neutral, dtype=float)
        n = len(targets)
        ours = {
            f"loopkin solve_dls_path ({name})": partial(_loopkin, arm, targets, neutral, False),
            f"loopkin solve_dls_path predict=True ({name})": partial(_loopkin, arm, targets, neutral, True),
        }
        peers: dict[str, Callable[[Any, Any], Any] | None] = {
            f"RTB ikine_LM ({name})": _rtb_solver(arm, "ikine_LM"),
            f"RTB ik_LM, C++ ({name})": _rtb_solver(arm, "ik_LM"),
            f"IKPy inverse_kinematics ({name})": _ikpy_solver(arm),
        }
        timings = time_interleaved(ours, n, fast_repeats)
        for label, solver in peers.items():
            if solver is None:
                rows.append(
                    Row(
                        "numerical IK",
                        label,
                        None,
                        float("nan"),
                        None,
                        samples=n,
                        extra={"note": "not installed: pip install -e '.[bench]'"},
                    )
                )
                continue
            warmup = {label: partial(solver, targets[:WARMUP_SAMPLES], neutral)}
            timings.update(time_interleaved({label: partial(solver, targets, neutral)}, n, peer_repeats, warmup))
        quality = {}
        for label, timing in timings.items():
            error = fk_errors(arm, timing.result, targets)
            quality[label] = {"success_rate": float(np.mean(error <= TOL)), "max_error_m": float(error.max())}
        for label in peers:
            if label in timings:
                timing = timings[label]
                rows.append(Row("numerical IK", label, None, timing.best_us, None, timing.median_us, n, quality[label]))
        for label in ours:
            for peer in peers:
                if peer in timings:
                    rows.append(
                        Row(
                            "numerical IK",
                            label,
                            peer,
                            timings[label].best_us,
                            ratio(timings[label].best_us, timings[peer].best_us),
                            timings[label].median_us,
                            n,
                            quality[label],
                        )
                    )
    return rows
