"""The paper's corner end to end: plan the loop (Boryga 2014, Table 1), map it to the three arms, check it, and
find each arm's fastest feasible speed.

Run from the top of a checkout: ``python examples/paper_corner.py``. It prints the loop's geometry and timing, and
for each arm whether every cross-check passed, its peak joint speed, and the fastest speed with the limit that binds.
"""

from __future__ import annotations

import numpy as np

import loopkin
from loopkin.feasibility import fit
from loopkin.pipeline import solve_arm
from loopkin.robots import load_arm

B, M, E = (0.5, 0.5, 1.0), (0.54, 0.53, 1.0), (0.54, 0.5, 1.0)  # [m], world frame (Table 1)


def main() -> None:
    plan = loopkin.plan_loop(B, M, E, vmax=0.25, delta=0.02)
    g, t = plan.geometry, plan.timing
    print(f"loop radius R = {g.R:.6f} m, centre O1 = {np.round(g.O1, 4).tolist()} m")
    print(f"t_BM = {t.t_BM:.6f} s, t_A = {t.t_A:.6f} s, t_e = {t.t_e:.5f} s")
    samples = plan.sample_uniform(0.001)  # (N, 3) arrays; dt = 1 ms
    speed = np.linalg.norm(samples.velocity, axis=1)
    print(f"{len(samples.t)} samples, peak tool speed {speed.max():.6f} m/s")
    for name in ("anthropomorphic", "scara", "cartesian"):
        arm = load_arm(name)
        solution = solve_arm(plan, samples, arm)
        qd_peak = np.abs(solution.motion.qd).max()
        fastest = fit(plan, arm)
        verdict = "every check passed" if solution.passed else "a check FAILED"
        print(
            f"{name}: {verdict} ({len(solution.checks)} checks), peak |qd| {qd_peak:.4f}; fastest "
            f"{fastest.v_max:.5f} m/s, bound by {fastest.binding.joint} {fastest.binding.quantity}"
        )


if __name__ == "__main__":
    main()
