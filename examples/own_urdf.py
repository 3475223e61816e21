"""Your own arm from its URDF: load it, follow the paper's corner with the tool held pointing down, and find its
fastest feasible speed.

Run from the top of a checkout: ``python examples/own_urdf.py [URDF TOOL_FRAME]`` (default: ``examples/my_arm.urdf``,
a small 6R arm, and its frame ``tool``). Equivalent to ``loopkin solve --urdf URDF --tool-frame TOOL_FRAME``.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

import loopkin
from loopkin.arms.urdf import load_urdf_arm
from loopkin.feasibility import fit
from loopkin.pipeline import solve_arm

HERE = Path(__file__).resolve().parent


def main(argv: list[str]) -> None:
    urdf, frame = (argv[0], argv[1]) if len(argv) == 2 else (str(HERE / "my_arm.urdf"), "tool")
    arm = load_urdf_arm(urdf, frame)  # numerical IK; base placed so that its home puts the tool at the corner
    plan = loopkin.plan_loop((0.5, 0.5, 1), (0.54, 0.53, 1), (0.54, 0.5, 1), vmax=0.25, delta=0.02)
    solution = solve_arm(plan, plan.sample_uniform(0.001), arm)
    print(f"{arm.name}: {arm.model.nv} joints, tool frame {frame!r}, orientation {solution.orientation_mode}")
    for check in solution.checks:
        print(f"  {check.name:24s} {check.max_error:.3e} <= {check.tolerance:.1e}: {check.passed}")
    error = np.linalg.norm(solution.tool_world - solution.samples.position, axis=1).max()
    print(f"largest FK error along the path {error:.2e} m")
    fastest = fit(plan, arm)
    print(
        f"fastest feasible speed {fastest.v_max:.5f} m/s, bound by {fastest.binding.joint} {fastest.binding.quantity}"
    )


if __name__ == "__main__":
    main(sys.argv[1:])
