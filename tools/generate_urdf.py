"""Write the three URDFs of the paper's manipulators (§4) into ``urdf/``: ``python tools/generate_urdf.py``.

The generated files are committed; ``tests/test_robots.py`` checks that they match this script's output.

Kinematics: the joint origins and axes are chosen so that Pinocchio's ``q`` is the paper's vector of configuration
coordinates and the tool frame follows Eqs. (15)-(17), (21)-(23) and (27)-(29) exactly, z up, zero positions as in
the paper. Link lengths come from :data:`loopkin.robots.PAPER_LENGTHS`.

Masses and inertias: every link is a union of aluminium primitives (density 2700 kg/m³): round tubes (outer and
inner diameter stated below), solid cylinders and solid boxes. Each primitive's inertia about its centre of mass:

- tube of mass m, length L, radii r_o, r_i along axis a: I_aa = m (r_o² + r_i²) / 2 and, about either transverse
  axis, m (3 (r_o² + r_i²) + L²) / 12 (a solid cylinder has r_i = 0);
- box of mass m, sides (a, b, c): I_xx = m (b² + c²) / 12 and cyclic;

and a link's inertia about its own centre of mass is the parallel-axis sum Σ (I_k + m_k (|d_k|² 1 - d_k d_kᵀ)),
d_k the offset of primitive k from the link's centre of mass. Motors, gearboxes, cables and payload are left out:
the masses are those of the bare structure, a lower bound for a real arm.

Visual and collision geometry are the same primitives (a tube is drawn as a full cylinder of its outer diameter).

Joint limits are catalogue-like values for arms of this size (not tuned to the paper's trajectory):

- anthropomorphic (reach 0.78 m, like a small 6-axis arm's first three axes): θ1 ±170°, θ2 -90°…+180°,
  θ3 ±150°; 180°/s on every joint; 60 / 100 / 50 N·m;
- SCARA (reach 0.96 m, like a 1 m industrial SCARA): θ1, θ2 ±149° (±2.6 rad); quill stroke λ3 0-0.3 m;
  3.0 rad/s, 5.0 rad/s, 1.0 m/s; 120 N·m, 60 N·m, 150 N;
- Cartesian (a ball-screw gantry with 0.5 m strokes): λ1 0-0.5 m, λ2 and λ3 ±0.25 m; 1.0 m/s each; 500 N
  vertical, 300 N horizontal.
"""

from __future__ import annotations

import math
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from loopkin.robots import PAPER_LENGTHS

DENSITY = 2700.0  # [kg/m³], aluminium
HALF_PI = math.pi / 2

# rpy [rad] turning a URDF cylinder (drawn along its local z) onto each axis.
_AXIS_RPY = {"x": (0.0, HALF_PI, 0.0), "y": (-HALF_PI, 0.0, 0.0), "z": (0.0, 0.0, 0.0)}
_AXIS_INDEX = {"x": 0, "y": 1, "z": 2}


@dataclass(frozen=True)
class Solid:
    """One aluminium primitive of a link: mass [kg], centre of mass (3,) [m], inertia about it (3, 3) [kg·m²]."""

    mass: float
    com: tuple[float, float, float]
    inertia: np.ndarray
    geometry: str  # URDF <geometry> content
    rpy: tuple[float, float, float]


def tube(axis: str, start: tuple[float, float, float], length: float, d_out: float, d_in: float = 0.0) -> Solid:
    """Round tube (solid cylinder if ``d_in`` = 0) along ``axis`` from ``start`` [m], ``length`` [m] long."""
    r_o, r_i = d_out / 2, d_in / 2
    mass = DENSITY * math.pi * (r_o**2 - r_i**2) * length
    axial = mass * (r_o**2 + r_i**2) / 2
    transverse = mass * (3 * (r_o**2 + r_i**2) + length**2) / 12
    k = _AXIS_INDEX[axis]
    inertia = np.diag([transverse] * 3)
    inertia[k, k] = axial
    com = list(start)
    com[k] += length / 2
    return Solid(
        mass, (com[0], com[1], com[2]), inertia, f'<cylinder radius="{r_o:g}" length="{length:g}"/>', _AXIS_RPY[axis]
    )


def box(center: tuple[float, float, float], size: tuple[float, float, float]) -> Solid:
    """Solid box of ``size`` (a, b, c) [m] centred at ``center`` [m], sides along the link axes."""
    a, b, c = size
    mass = DENSITY * a * b * c
    inertia = np.diag([mass * (b**2 + c**2) / 12, mass * (a**2 + c**2) / 12, mass * (a**2 + b**2) / 12])
    return Solid(mass, center, inertia, f'<box size="{a:g} {b:g} {c:g}"/>', (0.0, 0.0, 0.0))


@dataclass(frozen=True)
class Joint:
    name: str
    kind: str  # revolute, prismatic or fixed
    parent: str
    child: str
    xyz: tuple[float, float, float]
    axis: tuple[float, float, float] = (0.0, 0.0, 1.0)
    lower: float = 0.0
    upper: float = 0.0
    velocity: float = 0.0
    effort: float = 0.0


def _num(value: float) -> str:
    """Shortest text that reads back as the same float (no -0)."""
    return repr(float(value)) if value != 0 else "0"


def _f(values: tuple[float, ...] | list[float]) -> str:
    return " ".join(_num(v) for v in values)


def _link_xml(name: str, solids: list[Solid]) -> str:
    # Sums with math.fsum and elementwise numpy only: numpy's reductions and BLAS (a matrix product, a dot) pick
    # their kernels by CPU and round differently on different machines (the committed files must not depend on it).
    coms = np.array([s.com for s in solids])
    mass = math.fsum(s.mass for s in solids)
    com = np.array([math.fsum(s.mass * float(c[k]) for s, c in zip(solids, coms, strict=True)) for k in range(3)])
    com = com / mass
    inertia = np.zeros((3, 3))
    for s, c in zip(solids, coms, strict=True):
        d = c - com
        dd = math.fsum(float(x) * float(x) for x in d)
        inertia += s.inertia + s.mass * (dd * np.eye(3) - np.outer(d, d))  # parallel-axis theorem
    i = inertia
    lines = [
        f'  <link name="{name}">',
        "    <inertial>",
        f'      <origin xyz="{_f(list(com))}" rpy="0 0 0"/>',
        f'      <mass value="{_num(mass)}"/>',
        f'      <inertia ixx="{_num(i[0, 0])}" ixy="{_num(i[0, 1])}" ixz="{_num(i[0, 2])}" '
        f'iyy="{_num(i[1, 1])}" iyz="{_num(i[1, 2])}" izz="{_num(i[2, 2])}"/>',
        "    </inertial>",
    ]
    for tag in ("visual", "collision"):
        for s in solids:
            lines += [
                f"    <{tag}>",
                f'      <origin xyz="{_f(list(s.com))}" rpy="{_f(list(s.rpy))}"/>',
                f"      <geometry>{s.geometry}</geometry>",
            ]
            if tag == "visual":
                lines.append('      <material name="aluminium"/>')
            lines.append(f"    </{tag}>")
    lines.append("  </link>")
    return "\n".join(lines)


def _joint_xml(j: Joint) -> str:
    lines = [
        f'  <joint name="{j.name}" type="{j.kind}">',
        f'    <parent link="{j.parent}"/>',
        f'    <child link="{j.child}"/>',
        f'    <origin xyz="{_f(list(j.xyz))}" rpy="0 0 0"/>',
    ]
    if j.kind != "fixed":
        lines += [
            f'    <axis xyz="{_f(list(j.axis))}"/>',
            f'    <limit lower="{_num(j.lower)}" upper="{_num(j.upper)}" velocity="{_num(j.velocity)}" '
            f'effort="{_num(j.effort)}"/>',
        ]
    lines.append("  </joint>")
    return "\n".join(lines)


def _robot_xml(name: str, comment: str, links: dict[str, list[Solid]], joints: list[Joint]) -> str:
    parts = [
        '<?xml version="1.0"?>',
        "<!-- Generated by urdf/generate.py; do not edit by hand. -->",
        f"<!-- {comment} -->",
        f'<robot name="{name}">',
        '  <material name="aluminium"><color rgba="0.75 0.77 0.8 1"/></material>',
    ]
    parts += [_link_xml(link, solids) for link, solids in links.items()]
    parts += [_joint_xml(j) for j in joints]
    parts.append("</robot>")
    return "\n".join(parts) + "\n"


def _tool_flange(axis: str, start: tuple[float, float, float]) -> list[Solid]:
    """A 10 mm thick, 50 mm diameter flange ending at the tool point (the tool frame's origin)."""
    return [tube(axis, start, 0.01, 0.05)]


def anthropomorphic() -> str:
    """RRR arm, Eqs. (15)-(17): θ1 about z at the base, θ2 and θ3 about -y (positive lifts the link)."""
    L = PAPER_LENGTHS["anthropomorphic"]
    lam1, l2, l3 = L["lambda1"], L["l2"], L["l3"]
    deg = math.pi / 180
    links = {
        "base_link": [box((0.0, 0.0, -0.01), (0.25, 0.25, 0.02))],  # floor plate under the base origin
        # column tube OD 120 / ID 100 mm up to the shoulder, shoulder housing tube across it (along y)
        "link1": [tube("z", (0.0, 0.0, 0.0), lam1, 0.12, 0.10), tube("y", (0.0, -0.06, lam1), 0.12, 0.12, 0.10)],
        # upper arm tube OD 90 / ID 78 mm, elbow housing tube across it
        "link2": [tube("x", (0.0, 0.0, 0.0), l2, 0.09, 0.078), tube("y", (l2, -0.05, 0.0), 0.10, 0.09, 0.078)],
        "link3": [tube("x", (0.0, 0.0, 0.0), l3, 0.07, 0.06)],  # forearm tube OD 70 / ID 60 mm
        "tool": _tool_flange("x", (-0.01, 0.0, 0.0)),
    }
    joints = [
        Joint(
            "theta1",
            "revolute",
            "base_link",
            "link1",
            (0.0, 0.0, 0.0),
            (0.0, 0.0, 1.0),
            -170 * deg,
            170 * deg,
            math.pi,
            60.0,
        ),
        Joint(
            "theta2",
            "revolute",
            "link1",
            "link2",
            (0.0, 0.0, lam1),
            (0.0, -1.0, 0.0),
            -90 * deg,
            180 * deg,
            math.pi,
            100.0,
        ),
        Joint(
            "theta3",
            "revolute",
            "link2",
            "link3",
            (l2, 0.0, 0.0),
            (0.0, -1.0, 0.0),
            -150 * deg,
            150 * deg,
            math.pi,
            50.0,
        ),
        Joint("tool_joint", "fixed", "link3", "tool", (l3, 0.0, 0.0)),
    ]
    return _robot_xml("anthropomorphic", "RRR arm of Boryga & Kolodziej, Eqs. (15)-(17)", links, joints)


def scara() -> str:
    """RRP arm, Eqs. (21)-(23): θ1, θ2 about z, the quill λ3 slides down (-z) from the level λ1 + λ2."""
    L = PAPER_LENGTHS["scara"]
    lam1, lam2, l1, l2 = L["lambda1"], L["lambda2"], L["l1"], L["l2"]
    links = {
        # floor plate and the fixed column (tube OD 160 / ID 140 mm) up to the θ1 axis
        "base_link": [box((0.0, 0.0, -0.01), (0.3, 0.3, 0.02)), tube("z", (0.0, 0.0, 0.0), lam1, 0.16, 0.14)],
        # inner arm tube OD 100 / ID 88 mm, and the post (same tube) rising λ2 to the outer arm's level
        "link1": [tube("x", (0.0, 0.0, 0.0), l1, 0.10, 0.088), tube("z", (l1, 0.0, 0.0), lam2, 0.10, 0.088)],
        # outer arm tube OD 80 / ID 70 mm, and the quill housing (same tube) 100 mm tall around the quill
        "link2": [tube("x", (0.0, 0.0, 0.0), l2, 0.08, 0.07), tube("z", (l2, 0.0, -0.05), 0.10, 0.08, 0.07)],
        "link3": [tube("z", (0.0, 0.0, 0.0), 0.35, 0.025, 0.017)],  # quill tube OD 25 / ID 17 mm, 0.35 m long
        "tool": _tool_flange("z", (0.0, 0.0, 0.0)),
    }
    joints = [
        Joint("theta1", "revolute", "base_link", "link1", (0.0, 0.0, lam1), (0.0, 0.0, 1.0), -2.6, 2.6, 3.0, 120.0),
        Joint("theta2", "revolute", "link1", "link2", (l1, 0.0, lam2), (0.0, 0.0, 1.0), -2.6, 2.6, 5.0, 60.0),
        Joint("lambda3", "prismatic", "link2", "link3", (l2, 0.0, 0.0), (0.0, 0.0, -1.0), 0.0, 0.3, 1.0, 150.0),
        Joint("tool_joint", "fixed", "link3", "tool", (0.0, 0.0, 0.0)),
    ]
    return _robot_xml("scara", "RRP (SCARA) arm of Boryga & Kolodziej, Eqs. (21)-(23)", links, joints)


def cartesian() -> str:
    """PPP arm, Eqs. (27)-(29): λ1 lifts (+z), λ2 slides along +y at the top of the l2 post, λ3 pushes the ram -x."""
    l2 = PAPER_LENGTHS["cartesian"]["l2"]
    links = {
        # floor plate and the fixed vertical guide (solid box 60 × 60 mm) behind the carriage
        "base_link": [box((0.1, 0.0, -0.01), (0.3, 0.3, 0.02)), box((0.13, 0.0, 0.4), (0.06, 0.06, 0.8))],
        # Z carriage (box 200 × 100 × 30 mm) and the post (tube OD 60 / ID 50 mm) l2 high to the Y slide
        "link1": [box((0.05, 0.0, 0.015), (0.2, 0.1, 0.03)), tube("z", (0.0, 0.0, 0.0), l2, 0.06, 0.05)],
        # Y slide: a beam (tube OD 60 / ID 50 mm, 0.6 m) along y carried by the post, centred on the ram
        "link2": [tube("y", (0.0, -0.3, 0.0), 0.6, 0.06, 0.05)],
        # X ram: tube OD 50 / ID 40 mm, 0.55 m, from the tool point back along +x (it moves along -x)
        "link3": [tube("x", (0.0, 0.0, 0.0), 0.55, 0.05, 0.04)],
        "tool": _tool_flange("x", (0.0, 0.0, 0.0)),
    }
    joints = [
        Joint("lambda1", "prismatic", "base_link", "link1", (0.0, 0.0, 0.0), (0.0, 0.0, 1.0), 0.0, 0.5, 1.0, 500.0),
        Joint("lambda2", "prismatic", "link1", "link2", (0.0, 0.0, l2), (0.0, 1.0, 0.0), -0.25, 0.25, 1.0, 300.0),
        Joint("lambda3", "prismatic", "link2", "link3", (0.0, 0.0, 0.0), (-1.0, 0.0, 0.0), -0.25, 0.25, 1.0, 300.0),
        Joint("tool_joint", "fixed", "link3", "tool", (0.0, 0.0, 0.0)),
    ]
    return _robot_xml("cartesian", "PPP (Cartesian) arm of Boryga & Kolodziej, Eqs. (27)-(29)", links, joints)


GENERATORS = {"anthropomorphic": anthropomorphic, "scara": scara, "cartesian": cartesian}


def main() -> int:
    here = Path(__file__).resolve().parents[1] / "urdf"
    for name, generate in GENERATORS.items():
        (here / f"{name}.urdf").write_text(generate(), encoding="utf-8")
        print(f"wrote {here / f'{name}.urdf'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
