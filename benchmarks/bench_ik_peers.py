"""Benchmark: the UR5's IK against the peers a user would pick, on the same random poses in the same frames.

Poses: joint-uniform in ±π (numpy seed 0), placed by Pinocchio's FK of example-robot-data's ``ur5_robot.urdf``
(``tool0`` in ``base_link``). Every answer is checked by the same judge: Pinocchio's FK of the returned q against
the target pose, position [m] and rotation angle [rad].

- **Cold numerical IK** (issue 23's target: success ≥ TRAC-IK's, median ≤ 0.7× its median): loopkin's
  ``solve_task_cold`` (6-D pose task, seed table, then restarts) against TRAC-IK (``pytracik`` 0.0.3, the URDF's
  ``base_link`` → ``tool0`` chain, ``SolveType.Speed``), both from the zero configuration with a 5 ms wall-time
  budget per pose, interleaved pose by pose (load hits all alike). Success: within 5 ms and FK within the
  tolerance. loopkin is held to 1e-10 m / 1e-9 rad.
  TRAC-IK twice: at its default ``eps`` = 1e-5 (judged at 1e-5 m / 1e-5 rad: what its flag promises) and at
  ``eps`` = 1e-10 (judged at loopkin's 1e-10 m / 1e-9 rad: the same accuracy).
  Wall time is what the issue's target names; on a loaded machine TRAC-IK's two threads (KDL and SQP, run
  concurrently) wait for a core and its wall median inflates (here 10x its CPU time at load ≈ 8 on 2 cores), so
  each row also gives the median process CPU time and the loopkin rows their ratio in it.
- **Closed form, all 8 branches** (target: ≤ 0.3× the faster peer per pose): loopkin's ``ur_branches`` (batched,
  numpy) against IK-Geo (``ik-geo`` 1.0.3, ``get_ik`` per pose) and EAIK (``eaik`` 1.2.2: ``IK`` per pose and
  ``IK_batched``). Frames: EAIK's ``UrdfRobot`` reads the same URDF but ends at the last joint's origin with the
  base's orientation, so its pose is ``T_urdf · B⁻¹`` for the fixed ``B = T_eaik(0)⁻¹ T_urdf(0)``; IK-Geo is built
  from the same axes and offsets (``three_parallel_two_intersecting(H, P)``: its ``Robot.ur5()`` carries rounded
  DH lengths, 5e-5 m off this URDF) and its Python binding takes and returns rotation matrices transposed
  (column-major), which is passed accordingly. The conversions are made before the clock starts. A pose counts
  solved when all 8 branches come back and each is within 1e-9 m / 1e-9 rad by Pinocchio's FK.
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin

from common import Row, ratio, time_interleaved
from loopkin.ik.general import TOL_ORIENTATION, TOL_POSITION, cold_seeds, solve_task_cold
from loopkin.ik.tasks import make_task
from loopkin.ik.ur import URGeometry, ur_branches
from loopkin.robots import Arm, load_arm

POSES = 3000
BUDGET = 5e-3  # [s] per pose, wall time
TRACIK_DEFAULT_EPS = 1e-5
CLOSED_FORM_TOL = 1e-9  # [m] and [rad]
COLD_TARGET, CLOSED_TARGET = 0.7, 0.3  # issue 23's ratios


class _Judge:
    """Pinocchio's FK of the UR5 tool: position [m] and rotation [rad] errors against target poses (4, 4)."""

    def __init__(self, arm: Arm) -> None:
        self.model, self.data, self.frame = arm.model, arm.model.createData(), arm.tool_frame_id

    def pose(self, q: Any) -> Any:
        pin.framesForwardKinematics(self.model, self.data, np.asarray(q, dtype=float))
        return self.data.oMf[self.frame].homogeneous.copy()

    def errors(self, q: Any, target: Any) -> tuple[float, float]:
        T = self.pose(q)
        return (
            float(np.linalg.norm(T[:3, 3] - target[:3, 3])),
            float(np.linalg.norm(pin.log3(target[:3, :3].T @ T[:3, :3]))),
        )


def _poses(judge: _Judge, count: int) -> tuple[Any, Any]:
    """(N, 4, 4) tool poses and the (N, 6) configurations [rad] they were made from."""
    q = np.random.default_rng(0).uniform(-np.pi, np.pi, (count, 6))
    return np.array([judge.pose(qk) for qk in q]), q


def _loopkin_solver(arm: Arm) -> Any:
    """(k, pose) -> (q, flag): ``solve_task_cold`` from the zero configuration (the seed table built here, before
    any clock starts; the task is made outside the timed call)."""
    zero = np.zeros(arm.model.nq)
    data = arm.model.createData()
    cold_seeds(arm.model, arm.tool_frame_id, make_task(arm.model, "fixed", np.eye(3), arm.spec.hold_order, zero))

    def prepare(k: int, pose: Any) -> Any:
        task = make_task(arm.model, "fixed", pose[:3, :3], arm.spec.hold_order, zero)

        def solve() -> tuple[Any, bool]:
            q, flag, *_ = solve_task_cold(
                arm.model, data, arm.tool_frame_id, task, pose[:3, 3], zero, budget=BUDGET, seed=k
            )
            return q, bool(flag)

        return solve

    return prepare


def _tracik_solver(arm: Arm, eps: float) -> Any:
    """(k, pose) -> (q, flag): TRAC-IK (``SolveType.Speed``, :data:`BUDGET`, ``eps``) from the zero configuration."""
    import pytracik

    urdf = Path(arm.spec.urdf_path).read_text(encoding="utf-8")
    solver = pytracik.TRAC_IK("base_link", arm.spec.tool_frame, urdf, BUDGET, eps, pytracik.SolveType.Speed)
    zero = np.zeros(6)

    def prepare(k: int, pose: Any) -> Any:
        x, y, z, w = pin.Quaternion(pose[:3, :3]).coeffs()  # Pinocchio's order: x, y, z, w
        p = pose[:3, 3]

        def solve() -> tuple[Any, bool]:
            answer = pytracik.ik(solver, zero, p[0], p[1], p[2], x, y, z, w)
            return answer[1:], bool(answer[0])

        return solve

    return prepare


def _cold(solvers: dict[str, tuple[Any, tuple[float, float]]], judge: _Judge, poses: Any) -> dict[str, Any]:
    """Per solver, (N,) wall times [s], (N,) success (its flag, within :data:`BUDGET`, FK within its tolerance (m,
    rad)), (N,) FK position errors [m] and (N,) process CPU times [s] (every thread's: TRAC-IK runs two). Interleaved
    pose by pose, so load on the shared machine hits all alike."""
    n = len(poses)
    out = {name: (np.empty(n), np.zeros(n, dtype=bool), np.zeros(n), np.empty(n)) for name in solvers}
    for k, pose in enumerate(poses):
        for name, (prepare, (tol_p, tol_o)) in solvers.items():
            solve = prepare(k, pose)
            cpu, start = time.process_time(), time.perf_counter()
            q, flag = solve()
            elapsed, used = time.perf_counter() - start, time.process_time() - cpu
            ep, eo = judge.errors(q, pose)
            times, ok, worst, cpu_times = out[name]
            times[k], ok[k], worst[k] = elapsed, flag and ep <= tol_p and eo <= tol_o and elapsed <= BUDGET, ep
            cpu_times[k] = used
    return out


def _cold_row(label: str, baseline: str | None, result: Any, base_median: float | None, note: str) -> Row:
    times, ok, error, cpu = result
    median = float(np.median(times) * 1e6)
    extra = {
        "success_rate": float(ok.mean()),
        "max_error_m": float(error[ok].max(initial=0.0)),
        "cpu_median_us": float(np.median(cpu) * 1e6),
        "note": f"{100 * ok.mean():.2f} % solved, median {median / 1e3:.3f} ms, p99 "
        f"{np.quantile(times, 0.99) * 1e3:.2f} ms, median process CPU time "
        f"{np.median(cpu) * 1e3:.3f} ms; {note}",
    }
    return Row(
        "UR5 cold IK vs TRAC-IK",
        label,
        baseline,
        median,
        None if base_median is None else ratio(median, base_median),
        median,
        len(times),
        extra,
    )


def _all_branches_ok(judge: _Judge, q8: Any, pose: Any, q_true: Any) -> tuple[bool, float]:
    """Whether every exact answer (finite, not flagged least-squares) is within :data:`CLOSED_FORM_TOL` by FK, there
    are 8 or fewer, and the configuration the pose was made from is among them (to 1e-6 rad, angles wrapped); and the
    largest FK error of those answers [m or rad]."""
    q8 = [np.asarray(q, dtype=float) for q in q8]
    q8 = [q for q in q8 if np.isfinite(q).all()]
    worst = max((max(judge.errors(q, pose)) for q in q8), default=float("inf"))
    found = any(np.abs(np.angle(np.exp(1j * (q - q_true)))).max() <= 1e-6 for q in q8)
    return 0 < len(q8) <= 8 and worst <= CLOSED_FORM_TOL and found, worst


def _checked(results: Any) -> tuple[Any, float]:
    """(N,) flags and the largest FK error of a list of :func:`_all_branches_ok` results."""
    flags, worst = zip(*results, strict=True)
    return np.array(flags), float(max(worst))


def _exact(answer: Any) -> list[Any]:
    return [q for q, ls in zip(answer.Q, answer.is_LS, strict=True) if not ls]


def _closed_form_peers(arm: Arm, judge: _Judge, poses: Any, q_true: Any) -> dict[str, tuple[Any, tuple[Any, float]]]:
    """Per peer: (a call solving every pose, the (N,) all-8-correct flags of its answers), converted frames."""
    peers: dict[str, tuple[Any, tuple[Any, float]]] = {}
    try:
        import eaik.IK_URDF
    except ImportError:
        return peers
    else:
        robot = eaik.IK_URDF.UrdfRobot(str(arm.spec.urdf_path))
        B_inv = np.linalg.inv(np.linalg.inv(robot.fwdKin(np.zeros(6))) @ judge.pose(np.zeros(6)))
        theirs = np.ascontiguousarray(poses @ B_inv)  # T_eaik = T_urdf B⁻¹
        pose_list = list(theirs)
        single = robot.IK

        def eaik_each() -> Any:
            return [single(pose) for pose in pose_list]

        def eaik_batched() -> Any:
            return robot.IK_batched(pose_list, 1)

        answers = eaik_each()
        ok = _checked(
            _all_branches_ok(judge, _exact(a), p, qt) for a, p, qt in zip(answers, poses, q_true, strict=True)
        )
        peers["EAIK IK, per pose"] = (eaik_each, ok)
        batched = eaik_batched()
        ok_b = _checked(
            _all_branches_ok(judge, _exact(a), p, qt) for a, p, qt in zip(batched, poses, q_true, strict=True)
        )
        peers["EAIK IK_batched, 1 thread"] = (eaik_batched, ok_b)
        try:
            import ik_geo
        except ImportError:
            pass
        else:
            H, P = robot.getOriginal_H(), robot.getOriginal_P()  # (3, 6) axes, (3, 7) offsets of the URDF
            geo = ik_geo.Robot.three_parallel_two_intersecting(H.T.tolist(), P.T.tolist())
            Rt = [np.ascontiguousarray(p[:3, :3].T) for p in theirs]  # the binding's column-major rotation
            t = [np.ascontiguousarray(p[:3, 3]) for p in theirs]
            solve = geo.get_ik

            def geo_each() -> Any:
                return [solve(R, p) for R, p in zip(Rt, t, strict=True)]

            answers_g = geo_each()
            ok_g = _checked(
                _all_branches_ok(judge, [q for q, ls in a if not ls], p, qt)
                for a, p, qt in zip(answers_g, poses, q_true, strict=True)
            )
            peers["IK-Geo get_ik, per pose"] = (geo_each, ok_g)
    return peers


def run(quick: bool) -> list[Row]:
    arm = load_arm("ur5")
    judge = _Judge(arm)
    poses, q_true = _poses(judge, POSES)
    rows: list[Row] = []

    # 1. cold numerical IK against TRAC-IK, pose by pose interleaved
    ours_label = "loopkin solve_task_cold"
    solvers: dict[str, tuple[Any, tuple[float, float]]] = {
        ours_label: (_loopkin_solver(arm), (TOL_POSITION, TOL_ORIENTATION))
    }
    runs = {
        "TRAC-IK Speed, eps 1e-5 (default)": (TRACIK_DEFAULT_EPS, (TRACIK_DEFAULT_EPS, TRACIK_DEFAULT_EPS)),
        "TRAC-IK Speed, eps 1e-10": (TOL_POSITION, (TOL_POSITION, TOL_ORIENTATION)),
    }
    try:
        for label, (eps, tol) in runs.items():
            solvers[label] = (_tracik_solver(arm, eps), tol)
    except ImportError:
        rows.append(
            Row(
                "UR5 cold IK vs TRAC-IK",
                "TRAC-IK",
                None,
                float("nan"),
                None,
                samples=POSES,
                extra={"note": "not installed: pip install -e '.[bench]'"},
            )
        )
    results = _cold(solvers, judge, poses)
    ours_cold = results[ours_label]
    t_ours, ok_ours = ours_cold[0], ours_cold[1]
    if len(solvers) == 1:
        rows.append(_cold_row(ours_label, None, ours_cold, None, "1e-10 m / 1e-9 rad"))
    for label, (_, tol) in list(solvers.items())[1:]:
        peer = results[label]
        t_peer, ok_peer = peer[0], peer[1]
        median_peer = float(np.median(t_peer) * 1e6)
        rows.append(_cold_row(label, None, peer, None, f"judged at {tol[0]:g} m / {tol[1]:g} rad"))
        cpu_ratio = float(np.median(ours_cold[3]) / np.median(peer[3]))
        target = (
            f"target: success ≥ {100 * ok_peer.mean():.2f} % "
            f"({'met' if ok_ours.mean() >= ok_peer.mean() else 'missed'}), median ≤ "
            f"{COLD_TARGET * median_peer / 1e3:.3f} ms "
            f"({'met' if np.median(t_ours) * 1e6 <= COLD_TARGET * median_peer else 'missed'}); in process CPU "
            f"time (load-proof; TRAC-IK's two threads both counted) the medians' ratio is {cpu_ratio:.2f} "
            f"({'met' if cpu_ratio <= COLD_TARGET else 'missed'})"
        )
        rows.append(_cold_row(ours_label, label, ours_cold, median_peer, f"judged at 1e-10 m / 1e-9 rad; {target}"))

    # 2. the closed form, all 8 branches, against IK-Geo and EAIK
    geometry = URGeometry.from_model(arm.model)
    R, p = np.ascontiguousarray(poses[:, :3, :3]), np.ascontiguousarray(poses[:, :3, 3])
    ours = ur_branches(geometry, R, p)
    q8 = np.swapaxes(ours.q, 0, 1)  # (N, 8, 6)
    ok_ours_cf, worst_ours = _checked(_all_branches_ok(judge, q8[k], poses[k], q_true[k]) for k in range(len(poses)))
    peers = _closed_form_peers(arm, judge, poses, q_true)
    subjects = {"loopkin": lambda: ur_branches(geometry, R, p)} | {name: call for name, (call, _) in peers.items()}
    timing = time_interleaved(subjects, POSES, 3 if quick else 11)
    fastest = min((timing[name].best_us for name in peers), default=None)
    fastest_name = min(peers, key=lambda name: timing[name].best_us) if peers else None
    for name, (_, (ok, worst)) in peers.items():
        rows.append(
            Row(
                "UR5 closed form, 8 branches",
                name,
                None,
                timing[name].best_us,
                None,
                timing[name].median_us,
                POSES,
                {
                    "success_rate": float(ok.mean()),
                    "max_error_m": worst,
                    "note": "every exact branch within 1e-9 m/rad, the pose's q among them",
                },
            )
        )
    mine = timing["loopkin"].best_us
    met = "met" if fastest is not None and mine <= CLOSED_TARGET * fastest else "missed"
    rows.append(
        Row(
            "UR5 closed form, 8 branches",
            "loopkin ur_branches (batched)",
            fastest_name,
            mine,
            None if fastest is None else ratio(mine, fastest),
            timing["loopkin"].median_us,
            POSES,
            {
                "success_rate": float(ok_ours_cf.mean()),
                "max_error_m": worst_ours,
                "note": f"target ≤ {CLOSED_TARGET}× the faster peer: {met}",
            },
        )
    )
    return rows
