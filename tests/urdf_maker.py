"""A 6R test arm written as a URDF in the test (not shipped): spherical wrist, tool pointing down at q = 0.

Zero configuration: upper arm up (0.4 m), forearm level along +x (0.35 m), wrist axes x, y, z with the tool 0.15 m
below the wrist centre, tool z down. Every joint has limits ±2.5 rad, so the URDF's middle-of-range home is q = 0:
elbow at 90°, wrist axes 4 and 6 perpendicular, wrist centre 0.35 m off the base axis (well conditioned).
"""

from __future__ import annotations

from pathlib import Path

_LINK = """  <link name="{name}">
    <inertial><origin xyz="{com}"/><mass value="{mass}"/>
      <inertia ixx="{i}" iyy="{i}" izz="{i}" ixy="0" ixz="0" iyz="0"/></inertial>
  </link>
"""
_JOINT = """  <joint name="{name}" type="{kind}">
    <parent link="{parent}"/><child link="{child}"/>
    <origin xyz="{xyz}" rpy="{rpy}"/><axis xyz="{axis}"/>
    <limit lower="-2.5" upper="2.5" velocity="3.0" effort="150"/>
  </joint>
"""

#: (joint, parent, child, origin xyz, axis, child mass [kg], child centre of mass)
CHAIN = (
    ("j1", "base_link", "link1", "0 0 0.3", "0 0 1", 3.0, "0 0 0.05"),
    ("j2", "link1", "link2", "0 0 0", "0 1 0", 2.5, "0 0 0.2"),
    ("j3", "link2", "link3", "0 0 0.4", "0 1 0", 2.0, "0.175 0 0"),
    ("j4", "link3", "link4", "0.35 0 0", "1 0 0", 0.8, "0 0 0"),
    ("j5", "link4", "link5", "0 0 0", "0 1 0", 0.6, "0 0 -0.05"),
    ("j6", "link5", "link6", "0 0 -0.1", "0 0 1", 0.3, "0 0 -0.02"),
)


def test_arm_urdf(extra: str = "", chain: tuple[tuple[str, str, str, str, str, float, str], ...] = CHAIN) -> str:
    """URDF text of the test arm; ``extra`` is inserted before ``</robot>`` (for the error cases)."""
    parts = [
        '<?xml version="1.0"?>\n<robot name="testarm">\n',
        _LINK.format(name="base_link", com="0 0 0", mass=5.0, i=0.05),
    ]
    for joint, parent, child, xyz, axis, mass, com in chain:
        parts.append(_LINK.format(name=child, com=com, mass=mass, i=0.01))
        parts.append(
            _JOINT.format(name=joint, kind="revolute", parent=parent, child=child, xyz=xyz, rpy="0 0 0", axis=axis)
        )
    parts.append(_LINK.format(name="tool", com="0 0 0", mass=0.1, i=0.001))
    parts.append(
        '  <joint name="tool_joint" type="fixed"><parent link="link6"/><child link="tool"/>'
        '<origin xyz="0 0 -0.05" rpy="3.141592653589793 0 0"/></joint>\n'
    )
    parts.append(extra)
    parts.append("</robot>\n")
    return "".join(parts)


def write(folder: Path, name: str = "testarm.urdf", extra: str = "") -> Path:
    path = folder / name
    path.write_text(test_arm_urdf(extra))
    return path
