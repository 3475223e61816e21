"""A toy closed-form arm, registered from the tests only: a cylindrical RPP arm (base turn θ about z, a vertical
lift d, a radial slide r) and its IK family, to show that adding a family is one class plus one registry line.

Forward kinematics in the base frame: p = (r cos θ, r sin θ, H + d), H = 0.2 m the height of the slide. Inverse:
"front" θ = atan2(y, x), r = ρ; "back" θ = atan2(y, x) + π, r = -ρ (ρ = √(x² + y²)); both d = z - H. The branches
merge on the base axis (ρ = 0), where the Jacobian is singular.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from pathlib import Path

import numpy as np

from loopkin.arms.base import Arm, ArmSpec
from loopkin.arms.urdf import urdf_spec
from loopkin.errors import BranchLost, UnreachablePoint
from loopkin.ik.family import AnalyticFamily, IKPath, PathPoints
from loopkin.ik.tasks import ToolTask
from loopkin.inputs import FloatArray

#: Height of the radial slide above the base [m]; strokes of the lift and the slide [m].
H = 0.2
LIFT = (-0.5, 0.5)
SLIDE = (-1.0, 1.0)
#: The family's name in the registry (``ArmSpec.analytic``).
FAMILY = "toy_cylindrical"

URDF = f"""<?xml version="1.0"?>
<robot name="toy_cylindrical">
  <link name="base_link"><inertial><origin xyz="0 0 0"/><mass value="5"/>
    <inertia ixx="0.05" iyy="0.05" izz="0.05" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="turret"><inertial><origin xyz="0 0 0.05"/><mass value="2"/>
    <inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="column"><inertial><origin xyz="0 0 0"/><mass value="1.5"/>
    <inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="slide"><inertial><origin xyz="0.1 0 0"/><mass value="1"/>
    <inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="tool"><inertial><origin xyz="0 0 0"/><mass value="0.1"/>
    <inertia ixx="0.001" iyy="0.001" izz="0.001" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <joint name="turn" type="revolute"><parent link="base_link"/><child link="turret"/>
    <origin xyz="0 0 0"/><axis xyz="0 0 1"/><limit lower="-6.3" upper="6.3" velocity="5" effort="200"/></joint>
  <joint name="lift" type="prismatic"><parent link="turret"/><child link="column"/>
    <origin xyz="0 0 {H}"/><axis xyz="0 0 1"/><limit lower="{LIFT[0]}" upper="{LIFT[1]}" velocity="2" effort="500"/>
  </joint>
  <joint name="reach" type="prismatic"><parent link="column"/><child link="slide"/>
    <origin xyz="0 0 0"/><axis xyz="1 0 0"/><limit lower="{SLIDE[0]}" upper="{SLIDE[1]}" velocity="2" effort="500"/>
  </joint>
  <joint name="tool_joint" type="fixed"><parent link="slide"/><child link="tool"/><origin xyz="0 0 0"/></joint>
</robot>
"""


def toy_spec(folder: Path) -> ArmSpec:
    """The toy arm's registry entry (the URDF written into ``folder``), home θ = 0, d = 0, r = 0.5 m, naming the
    family :data:`FAMILY` and its two branches."""
    path = folder / "toy_cylindrical.urdf"
    path.write_text(URDF)
    spec = urdf_spec(path, "tool", home=np.array([0.0, 0.0, 0.5]))
    return dataclasses.replace(spec, analytic=FAMILY, branches=("front", "back"), default_branch="front")


class ToyCylindrical(AnalyticFamily):
    """The closed form of the toy arm with the position task (orientation ``free``)."""

    modes = ("free",)

    def task_branches(self, arm: Arm, task: ToolTask, points_base: FloatArray) -> Mapping[str, FloatArray]:
        p = np.asarray(points_base, dtype=float)
        rho = np.hypot(p[:, 0], p[:, 1])
        phi = np.arctan2(p[:, 1], p[:, 0])
        d = p[:, 2] - H
        return {
            "front": np.column_stack([phi, d, rho]),
            "back": np.column_stack([np.where(phi < 0.0, phi + np.pi, phi - np.pi), d, -rho]),
        }

    def solve(self, arm: Arm, task: ToolTask | None, points: PathPoints, branch: str) -> IKPath:
        assert task is not None
        q = np.array(self.task_branches(arm, task, points.base)[branch])
        out = ~((LIFT[0] <= q[:, 1]) & (q[:, 1] <= LIFT[1]) & (SLIDE[0] <= q[:, 2]) & (q[:, 2] <= SLIDE[1]))
        if out.any():
            k = int(np.flatnonzero(out)[0])
            excess = max(LIFT[0] - q[k, 1], q[k, 1] - LIFT[1], SLIDE[0] - q[k, 2], q[k, 2] - SLIDE[1])
            raise UnreachablePoint(
                arm=arm.name, sample=k, t=float(points.t[k]), point=points.world[k], distance=float(excess)
            )
        on_axis = np.abs(q[:, 2]) <= 1e-9
        if on_axis.any():
            k = int(np.flatnonzero(on_axis)[0])
            raise BranchLost(
                arm=arm.name, branch=branch, sample=k, t=float(points.t[k]), detail="tool on the base axis"
            )
        q[:, 0] = np.unwrap(q[:, 0])
        return IKPath(q)
