"""A 3-D polyline with a different strategy at every corner (loop, blend, stop, loop, blend), clothoid
transitions, solved on the SCARA.

Run from the top of a checkout: ``python examples/polyline.py``. Equivalent to ``loopkin solve --arm scara
--waypoints "…" --corners loop,blend,stop,loop,blend --transition clothoid --radius 0.01 --vmax 0.1``.
"""

from __future__ import annotations

import numpy as np

from loopkin.paths.polyline import plan_polyline
from loopkin.pipeline import solve_arm
from loopkin.robots import load_arm

WAYPOINTS = [  # [m], world frame
    (0.45, 0.35, 0.95),
    (0.55, 0.40, 1.00),
    (0.50, 0.55, 1.05),
    (0.40, 0.50, 1.00),
    (0.45, 0.42, 0.95),
    (0.55, 0.50, 1.00),
    (0.60, 0.45, 1.05),
]


def main() -> None:
    plan = plan_polyline(
        WAYPOINTS, ["loop", "blend", "stop", "loop", "blend"], vmax=0.1, radius=0.01, transition="clothoid"
    )
    print(f"{len(WAYPOINTS)} waypoints, length {plan.length:.6f} m, duration {plan.duration:.4f} s")
    print(f"acceleration jumps: {len(plan.acceleration_jumps)}")
    samples = plan.sample_uniform(0.001)
    names = list(dict.fromkeys(samples.segment_names))
    print(f"{len(names)} pieces: {', '.join(names[:6])}, …")
    jerk = np.linalg.norm(samples.jerk, axis=1).max()
    print(f"peak tool jerk {jerk:.3f} m/s^3")
    scara = solve_arm(plan, samples, load_arm("scara"))
    print(f"scara: {'every check passed' if scara.passed else 'a check FAILED'} ({len(scara.checks)} checks)")


if __name__ == "__main__":
    main()
