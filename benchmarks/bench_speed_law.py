"""Benchmark: loopkin's ``fastest`` speed law against TOPP-RA 0.6.10 on the same joint path and limits (issue 24).

For each arm (the paper's three and the UR5) on the paper's corner: the joint path q(s) by arc length from loopkin's
IK (:func:`loopkin.speedlaw.joint_path.joint_path`), given to TOPP-RA as a cubic spline through 3001 samples (its
``SplineInterpolator``) with the same joint velocity, acceleration and effort limits (``pin.rnea`` as its inverse
dynamics), solved on 3000 gridpoints (``ParametrizeConstAccel``). Reported side by side, timed in one run
(interleaved repeats, best of them):

- cycle time [s] and the ratio loopkin / TOPP-RA;
- the worst limit use at a 10× finer check (0.1 ms uniform in time) — loopkin's law composed with the plan and
  solved like ``solve`` (:func:`loopkin.speedlaw.utilisation`), TOPP-RA's trajectory through ``pin.rnea`` on its
  own spline — as (peak / limit − 1): positive means exceeded;
- the compute time [s] of each (loopkin: IK of the joint path included; TOPP-RA: spline, constraints, solve;
  best of the repeats after one untimed warm-up each, which also loads loopkin's compiled kernels) and their
  ratio, as wall clock and as process CPU time (both run on one thread; on a shared machine the CPU time is the
  one that other work does not inflate);
- ``--tool-acc-max`` at half the free law's peak tool acceleration: cycle time with the default polygon (16
  two-sided rows) against a polygon four times finer (64), the cost of its conservatism;
- loopkin's paper law (``fit``: fastest constant v) for reference;
- ``--corner-speed 0.25 --corner-hold 0.02``: loopkin's cycle time and the tool speed's largest deviation from 0.25
  m/s on the held stretches;
- with jerk limits (the Panda's own table, with and without clothoid transitions; the UR5 with 2000 rad/s³ on every
  joint, which makes the paper's law infeasible): the jerk-limited law's cycle time against the jerk-free optimum
  and the paper's law (``fit``), its worst limit use at 20 µs, its compute time (wall clock and process time, best
  of two runs); and with a held corner speed (the Panda with clothoids at 0.1 m/s held 0.01 m, the UR5 at 0.25 m/s
  held 0.02 m): the cycle time against the jerk-free law under the same hold, the held speed's largest error.

Run: ``PYTHONPATH=src python benchmarks/bench_speed_law.py [--quick] [--repeats N] [--json FILE]``.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys
import time
from collections.abc import Callable
from typing import Any

import numpy as np
import pinocchio as pin

from common import PAPER_CORNER, machine, paper_plan
from loopkin.feasibility import fit
from loopkin.paths.polyline import plan_polyline
from loopkin.robots import ARM_NAMES, Arm, load_arm
from loopkin.speedlaw import NodeLaw, SmoothLaw, cartesian, fastest, fastest_jerk, held_stretches, jerk_use, utilisation
from loopkin.speedlaw.joint_path import PathPlan, joint_path

GRIDPOINTS = 3000
FINE_DT = 1e-4  # [s]: 10× finer than the CLI's default 1 ms


def path_samples(plan: PathPlan, arm: Arm, count: int) -> tuple[np.ndarray, np.ndarray]:
    """(count,) arc lengths [m] and (count, nq) joint positions of loopkin's IK along the plan."""
    starts = plan.path.starts
    s = np.linspace(0.0, float(starts[-1]), count)
    piece = np.clip(np.searchsorted(starts, s, side="right") - 1, 0, len(plan.path.pieces) - 1)
    return s, joint_path(plan, arm, piece, s).q


def toppra_solve(s: np.ndarray, q: np.ndarray, arm: Arm, gridpoints: int) -> Any:
    """TOPP-RA's time-optimal trajectory on the spline through (s, q) under the arm's limits."""
    import toppra
    import toppra.algorithm as algo
    import toppra.constraint as constraint

    toppra.setup_logging("WARNING")
    limits = arm.limits
    path = toppra.SplineInterpolator(s, q)
    cons: list[Any] = []
    v = limits.velocity
    if np.isfinite(v).all():
        cons.append(constraint.JointVelocityConstraint(np.column_stack([-v, v])))
    a = limits.acceleration
    if np.isfinite(a).all():
        cons.append(constraint.JointAccelerationConstraint(np.column_stack([-a, a])))
    tau = limits.effort
    if np.isfinite(tau).all():
        model, data = arm.model, arm.model.createData()

        def inv_dyn(qi: Any, vi: Any, ai: Any) -> Any:
            return pin.rnea(model, data, qi, vi, ai)

        cons.append(constraint.JointTorqueConstraint(inv_dyn, np.column_stack([-tau, tau]), np.zeros(len(tau))))
    grid = np.linspace(0.0, float(s[-1]), gridpoints + 1)
    instance = algo.TOPPRA(cons, path, gridpoints=grid, parametrizer="ParametrizeConstAccel")
    return instance.compute_trajectory(0, 0)


def toppra_use(traj: Any, arm: Arm, dt: float) -> float:
    """The worst (peak / limit − 1) of TOPP-RA's trajectory over velocity, acceleration and effort at step ``dt``."""
    t = np.linspace(0.0, traj.duration, int(np.ceil(traj.duration / dt)) + 1)
    q, qd, qdd = traj(t, 0), traj(t, 1), traj(t, 2)
    model, data = arm.model, arm.model.createData()
    tau = np.array([pin.rnea(model, data, a, b, c) for a, b, c in zip(q, qd, qdd, strict=True)])
    lim = arm.limits
    worst = -1.0
    for values, bound in ((qd, lim.velocity), (qdd, lim.acceleration), (tau, lim.effort)):
        finite = np.isfinite(bound)
        if finite.any():
            worst = max(worst, float((np.abs(values[:, finite]) / bound[finite]).max()) - 1.0)
    return worst


def timed_call(fn: Callable[[], Any]) -> tuple[float, float, Any]:
    """(wall [s], process CPU [s], result) of one call."""
    wall, cpu = time.perf_counter(), time.process_time()
    out = fn()
    return time.perf_counter() - wall, time.process_time() - cpu, out


def peak_tool_acceleration(plan: PathPlan, law: NodeLaw) -> float:
    """The largest |tool acceleration| [m/s²] at 10 µs steps and on both sides of every node."""
    t = np.concatenate(
        [law.times_uniform(1e-5), np.clip(np.concatenate([law.times - 1e-10, law.times + 1e-10]), 0.0, law.duration)]
    )
    return float(np.linalg.norm(cartesian(plan, law, t).acceleration, axis=1).max())


def held_deviation(plan: PathPlan, law: NodeLaw | SmoothLaw, speed: float, hold: float) -> float:
    """The largest |tool speed − ``speed``| [m/s] at 10 µs steps over the held stretches."""
    held = held_stretches(plan, speed, hold)
    assert held is not None
    t = law.times_uniform(1e-5)
    samples = cartesian(plan, law, t)
    on = np.zeros(t.size, dtype=bool)
    for lo, hi in held.stretches:
        on |= (samples.distance >= lo) & (samples.distance <= hi)
    return float(np.abs(np.linalg.norm(samples.velocity[on], axis=1) - speed).max())


def run(quick: bool, repeats: int = 3) -> list[dict[str, Any]]:
    plan = paper_plan()
    repeats = 1 if quick else repeats
    out: list[dict[str, Any]] = []
    for name in (*ARM_NAMES, "ur5"):
        arm = load_arm(name)
        s, q = path_samples(plan, arm, GRIDPOINTS + 1)
        ours_time: list[float] = []
        theirs_time: list[float] = []
        ours_cpu: list[float] = []
        theirs_cpu: list[float] = []
        fastest(plan, arm, gridpoints=GRIDPOINTS)  # warm-up (untimed), as TOPP-RA's next line
        toppra_solve(s, q, arm, GRIDPOINTS)
        law = traj = None
        for _ in range(repeats):  # interleaved
            t_ours, c_ours, law = timed_call(lambda arm=arm: fastest(plan, arm, gridpoints=GRIDPOINTS))
            t_theirs, c_theirs, traj = timed_call(lambda arm=arm, s=s, q=q: toppra_solve(s, q, arm, GRIDPOINTS))
            ours_time.append(t_ours)
            theirs_time.append(t_theirs)
            ours_cpu.append(c_ours)
            theirs_cpu.append(c_theirs)
        assert law is not None and traj is not None
        peak = peak_tool_acceleration(plan, law)
        bound = 0.5 * peak
        acc16 = fastest(plan, arm, gridpoints=GRIDPOINTS, tool_acc_max=bound)
        acc64 = fastest(plan, arm, gridpoints=GRIDPOINTS, tool_acc_max=bound, tool_acc_sides=64)
        use = utilisation(plan, arm, law, law.times_uniform(FINE_DT))
        paper = fit(plan, arm)
        corner = fastest(plan, arm, gridpoints=GRIDPOINTS, corner_speed=0.25, corner_hold=0.02)
        row = {
            "arm": name,
            "fastest_s": law.duration,
            "toppra_s": float(traj.duration),
            "ratio": law.duration / float(traj.duration),
            "fastest_excess_fine": use.worst - 1.0,
            "toppra_excess_fine": toppra_use(traj, arm, FINE_DT),
            "fastest_compute_s": min(ours_time),
            "toppra_compute_s": min(theirs_time),
            "compute_ratio": min(ours_time) / min(theirs_time),
            "fastest_cpu_s": min(ours_cpu),
            "toppra_cpu_s": min(theirs_cpu),
            "cpu_ratio": min(ours_cpu) / min(theirs_cpu),
            "tool_acc_max": bound,
            "tool_acc_16_s": acc16.duration,
            "tool_acc_64_s": acc64.duration,
            "tool_acc_peak_16": peak_tool_acceleration(plan, acc16) / bound,
            "paper_fit_s": paper.cycle_time,
            "binding": [f"{a.joint} {a.quantity}" for a in law.binding],
            "corner_s": corner.duration,
            "corner_speed_error": held_deviation(plan, corner, 0.25, 0.02),
        }
        out.append(row)
        print(json.dumps(row), file=sys.stderr, flush=True)
    return out


def run_jerk(gridpoints: int, quick: bool) -> list[dict[str, Any]]:
    """The jerk-limited rows (module docstring)."""
    corner = paper_plan()
    clothoid = plan_polyline([list(p) for p in PAPER_CORNER], "loop", vmax=0.25, delta=0.02, transition="clothoid")
    panda, ur5 = load_arm("panda"), load_arm("ur5")
    ur5_limits = dataclasses.replace(ur5.limits, jerk=np.full(6, 2000.0))
    out = []
    cases = (
        ("panda, paper corner", corner, panda, None, None),
        ("panda, clothoid transitions", clothoid, panda, None, None),
        ("ur5, jerk 2000 rad/s³", corner, ur5, ur5_limits, None),
        ("panda, clothoids, corner 0.1 m/s held 0.01 m", clothoid, panda, None, (0.1, 0.01)),
        ("ur5, jerk 2000 rad/s³, corner 0.25 m/s held 0.02 m", corner, ur5, ur5_limits, (0.25, 0.02)),
    )
    for label, plan, arm, limits, hold in cases:
        speed = {} if hold is None else {"corner_speed": hold[0], "corner_hold": hold[1]}
        wall, cpu = [], []
        for _ in range(1 if quick else 2):  # best of the repeats, wall clock and process time
            start, start_cpu = time.perf_counter(), time.process_time()
            law = fastest_jerk(plan, arm, gridpoints=gridpoints, limits=limits, **speed)
            wall.append(time.perf_counter() - start)
            cpu.append(time.process_time() - start_cpu)
        use = jerk_use(plan, arm, law, law.times_uniform(2e-5), limits)
        free = fastest(plan, arm, gridpoints=GRIDPOINTS, limits=limits, **speed)
        paper = fit(plan, arm, limits=limits) if hold is None else None
        row = {
            "case": label,
            "jerk_law_s": law.duration,
            "jerk_free_s": free.duration,
            "paper_fit_s": None if paper is None else paper.cycle_time,
            "worst_use_20us": use.worst,
            "compute_s": min(wall),
            "compute_cpu_s": min(cpu),
            "iterations": law.iterations,
            "slow_down": law.scale,
            "stops": int((law.ramp != 0).sum() // 2 - 1),
            "held_speed_error": None if hold is None else held_deviation(plan, law, *hold),
        }
        out.append(row)
        print(json.dumps(row), file=sys.stderr, flush=True)
    return out


def jerk_table(rows: list[dict[str, Any]]) -> str:
    lines = [
        "| case | jerk-limited fastest [s] | jerk-free fastest [s] | paper law (fit) [s] | worst use at 20 µs | "
        "compute [s] wall | CPU | stops inside the path | held speed error [m/s] |",
        "| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |",
    ]
    for r in rows:
        paper = "—" if r["paper_fit_s"] is None else f"{r['paper_fit_s']:.4f}"
        held = "—" if r["held_speed_error"] is None else f"{r['held_speed_error']:.1e}"
        lines.append(
            f"| {r['case']} | {r['jerk_law_s']:.4f} | {r['jerk_free_s']:.4f} | {paper} | "
            f"{r['worst_use_20us']:.9f} | {r['compute_s']:.2f} | {r['compute_cpu_s']:.2f} | {r['stops']} | "
            f"{held} |"
        )
    return "\n".join(lines)


def table(rows: list[dict[str, Any]]) -> str:
    lines = [
        "| arm | paper law (fit) [s] | fastest [s] | TOPP-RA [s] | fastest / TOPP-RA | excess at 0.1 ms: fastest | "
        "TOPP-RA | compute [s]: fastest | TOPP-RA | compute: fastest / TOPP-RA | CPU [s]: fastest | TOPP-RA | "
        "CPU: fastest / TOPP-RA | corner 0.25 m/s, hold 0.02 m [s] | held speed error [m/s] | tool acc. bound "
        "[m/s²] | cycle: 16 rows | 64 rows | peak / bound |",
        "| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: "
        "| ---: | ---: | ---: | ---: | ---: |",
    ]
    for r in rows:
        lines.append(
            f"| {r['arm']} | {r['paper_fit_s']:.4f} | {r['fastest_s']:.5f} | {r['toppra_s']:.5f} | {r['ratio']:.4f} | "
            f"{r['fastest_excess_fine']:+.1e} | {r['toppra_excess_fine']:+.1e} | {r['fastest_compute_s']:.3f} | "
            f"{r['toppra_compute_s']:.3f} | {r['compute_ratio']:.2f} | {r['fastest_cpu_s']:.3f} | "
            f"{r['toppra_cpu_s']:.3f} | {r['cpu_ratio']:.2f} | {r['corner_s']:.5f} | {r['corner_speed_error']:.1e} | "
            f"{r['tool_acc_max']:.4g} | {r['tool_acc_16_s']:.6f} | {r['tool_acc_64_s']:.6f} | "
            f"{r['tool_acc_peak_16']:.10f} |"
        )
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n", 1)[0])
    parser.add_argument("--quick", action="store_true", help="one repeat instead of --repeats")
    parser.add_argument("--repeats", type=int, default=3, help="timed repeats of each side (best reported)")
    parser.add_argument("--json", help="write the rows and the machine to this file")
    parser.add_argument("--jerk-gridpoints", type=int, default=300, help="grid of the jerk-limited law")
    parser.add_argument("--skip-jerk", action="store_true", help="only the second-order rows")
    parser.add_argument("--jerk-only", action="store_true", help="only the jerk-limited rows")
    args = parser.parse_args()
    rows = [] if args.jerk_only else run(args.quick, args.repeats)
    jerk_rows = [] if args.skip_jerk else run_jerk(args.jerk_gridpoints, args.quick)
    if rows:
        print(table(rows))
    if jerk_rows:
        print()
        print(jerk_table(jerk_rows))
    if args.json:
        with open(args.json, "w", encoding="utf-8") as f:
            json.dump({"machine": machine(), "rows": rows, "jerk_rows": jerk_rows}, f, indent=1)


if __name__ == "__main__":
    main()
