"""The paper's figures (Figs. 4-7, 9-11, 13-15, 17-19) and the torques and tool jerk it does not show.

matplotlib's object API with the Agg canvas (no pyplot, no display). One function per figure; each returns a
``Figure``; :func:`save_figure` writes it atomically as PNG.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from loopkin.errors import InvalidInput
from loopkin.inputs import FloatArray
from loopkin.output.files import atomic_write
from loopkin.paths.path import CartesianSamples
from loopkin.paths.plan import Plan

DPI = 200  # print quality
_AXES = ("x", "y", "z")


def new_figure(rows: int = 1, cols: int = 1, height: float = 3.2) -> tuple[Figure, Any]:
    """A blank figure 7.5 in wide and ``height`` in per row, with a ``rows`` × ``cols`` array of axes (always 2-D);
    every loopkin figure starts here (also :mod:`loopkin.output.feasibility`'s)."""
    fig = Figure(figsize=(7.5, height * rows), layout="constrained")
    FigureCanvasAgg(fig)
    return fig, fig.subplots(rows, cols, squeeze=False)


def _mark_loop(ax: Axes, plan: Plan) -> None:
    """Shade every loop and blend (the loop period M→T1→T2→M of the paper) and mark every pass through a corner
    point, as the paper does for its one loop."""
    shaded = False
    for mark in plan.marks:
        if mark.span is not None:
            ax.axvspan(
                *mark.span,
                color="tab:orange",
                alpha=0.12,
                lw=0,
                label=mark.label if len(plan.marks) == 1 else ("loops and blends" if not shaded else None),
            )
            shaded = True
        for name, t in mark.passages:
            _passage(ax, t, name)
    ax.set_xlim(0.0, plan.duration)
    ax.grid(True, lw=0.3)


def _passage(ax: Axes, t: float, name: str) -> None:
    """A dashed line at time ``t`` [s] labelled ``name`` at the top of the axes."""
    ax.axvline(t, color="tab:orange", lw=0.8, ls="--")
    ax.annotate(
        name,
        (t, 0.98),
        xycoords=("data", "axes fraction"),
        ha="left",
        va="top",
        fontsize=8,
        xytext=(2, 0),
        textcoords="offset points",
    )


def _mark_tangent_points(ax: Axes, plan: Plan) -> None:
    """Dotted lines where the acceleration jumps: T1 and T2 (labelled) for the paper's loop, every jump of any
    other plan. The joint accelerations jump there too (the centripetal acceleration switches on and off)."""
    jumps = [float(t) for t in plan.acceleration_jumps]
    names = plan.jump_labels
    for t, name in zip(jumps, names, strict=True):
        ax.axvline(t, color="tab:green", lw=0.8, ls=":")
        if name is not None:
            ax.annotate(
                name,
                (t, 0.02),
                xycoords=("data", "axes fraction"),
                ha="left",
                va="bottom",
                fontsize=8,
                color="tab:green",
                xytext=(2, 0),
                textcoords="offset points",
            )


def _axes_used(samples: CartesianSamples) -> tuple[int, ...]:
    """x and y, as in the paper's planar figures, plus z when the path is not horizontal."""
    z_moves = np.ptp(samples.position[:, 2]) > 1e-12
    return (0, 1, 2) if z_moves else (0, 1)


def fig_path(plan: Plan, samples: CartesianSamples) -> Figure:
    """Fig. 4: the path in xyz with B, M, E, T1, T2 and O1 marked."""
    fig = Figure(figsize=(6.5, 5.5), layout="constrained")
    FigureCanvasAgg(fig)
    ax = fig.add_subplot(projection="3d")
    p = samples.position
    ax.plot(p[:, 0], p[:, 1], p[:, 2], color="tab:blue", lw=1.5, label="path")
    for name, point in plan.markers.items():
        ax.scatter(*point, s=18, color="tab:red" if "O" in name else "k")
        ax.text(*point, f"  {name}", fontsize=9)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_zlabel("z [m]")
    ax.set_title("End-effector path (Fig. 4)")
    span = np.ptp(p, axis=0).max() / 2
    centre = (p.max(axis=0) + p.min(axis=0)) / 2
    ax.set_xlim(centre[0] - span, centre[0] + span)
    ax.set_ylim(centre[1] - span, centre[1] + span)
    ax.set_zlim(centre[2] - span, centre[2] + span)
    ax.set_box_aspect((1.0, 1.0, 1.0))  # equal limits and an equal box: a circle looks round
    return fig


def fig_positions(plan: Plan, samples: CartesianSamples) -> Figure:
    """Fig. 5: a) positions over time; b) position along the path."""
    fig, ax = new_figure(2, 1)
    for k in _axes_used(samples):
        ax[0, 0].plot(samples.t, samples.position[:, k], label=f"$s_{_AXES[k]}$")
    ax[0, 0].set_ylabel("position [m]")
    ax[0, 0].set_title("a) end-effector position (Fig. 5)")
    ax[1, 0].plot(samples.t, samples.distance, color="k", label="$s$ along the path")
    ax[1, 0].set_ylabel("path length [m]")
    ax[1, 0].set_title("b) along the path")
    for a in ax[:, 0]:
        _mark_loop(a, plan)
        a.set_xlabel("t [s]")
        a.legend(fontsize=8, loc="best")
    return fig


def _vector_figure(
    plan: Plan, samples: CartesianSamples, values: FloatArray, symbol: str, name: str, unit: str, title: str
) -> Figure:
    fig, ax = new_figure(1, 1, height=3.6)
    a = ax[0, 0]
    for k in _axes_used(samples):
        a.plot(samples.t, values[:, k], lw=1.2, label=f"${symbol}_{_AXES[k]}$")
    a.plot(samples.t, np.linalg.norm(values, axis=1), color="k", lw=1.5, label=f"$|{symbol}|$")
    a.set_xlabel("t [s]")
    a.set_ylabel(f"{name} [{unit}]")
    a.set_title(title)
    _mark_loop(a, plan)
    a.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0))  # beside the axes: never over a curve
    return fig


def fig_velocities(plan: Plan, samples: CartesianSamples) -> Figure:
    """Fig. 6: velocity components and resultant."""
    return _vector_figure(plan, samples, samples.velocity, "v", "velocity", "m/s", "End-effector velocity (Fig. 6)")


def fig_accelerations(plan: Plan, samples: CartesianSamples) -> Figure:
    """Fig. 7: acceleration components and resultant."""
    return _vector_figure(
        plan, samples, samples.acceleration, "a", "acceleration", "m/s²", "End-effector acceleration (Fig. 7)"
    )


def fig_jerk(plan: Plan, samples: CartesianSamples) -> Figure:
    """The tool's jerk, which the paper does not show (zero at B, M and E)."""
    return _vector_figure(plan, samples, samples.jerk, "j", "jerk", "m/s³", "End-effector jerk")


#: (attribute, symbol, unit suffix, title) of each joint-space figure.
JOINT_QUANTITIES = {
    "q": ("displacement", "", "joint displacement"),
    "qd": ("velocity", "/s", "joint velocity"),
    "qdd": ("acceleration", "/s²", "joint acceleration"),
    "tau": ("torque", "", "joint torque / force"),
}

#: The paper's figure numbers for each arm and quantity.
PAPER_FIGURES = {
    "anthropomorphic": {"q": 9, "qd": 10, "qdd": 11},
    "scara": {"q": 13, "qd": 14, "qdd": 15},
    "cartesian": {"q": 17, "qd": 18, "qdd": 19},
}


def fig_joints(
    plan: Plan,
    arm: str,
    t: FloatArray,
    values: FloatArray,
    joint_names: Sequence[str],
    prismatic: Sequence[bool],
    quantity: str,
    limits: tuple[FloatArray, FloatArray] | None = None,
) -> Figure:
    """Joint displacements, velocities, accelerations (Figs. 9-11, 13-15, 17-19) or torques of one arm.

    ``values`` is (N, nv); ``prismatic[i]`` selects the unit of joint i (m or rad; N or N·m for torques);
    ``limits``: (nv,) lower and upper bounds of this quantity, drawn as red dashed lines where finite. The loop is
    shaded, the passes through M dashed, T1 and T2 (where q̈ jumps) dotted.
    """
    _, suffix, title = JOINT_QUANTITIES[quantity]
    n = len(joint_names)
    fig, ax = new_figure(n, 1, height=2.2)
    for i, (name, linear) in enumerate(zip(joint_names, prismatic, strict=True)):
        a = ax[i, 0]
        a.plot(t, values[:, i], color=f"C{i}", lw=1.3)
        unit = ("N" if linear else "N·m") if quantity == "tau" else ("m" if linear else "rad") + suffix
        a.set_ylabel(f"{name} [{unit}]")
        if limits is not None:
            for bound in (limits[0][i], limits[1][i]):
                if np.isfinite(bound):
                    a.axhline(float(bound), color="tab:red", lw=0.9, ls="--", label="limit")
        _mark_loop(a, plan)
        _mark_tangent_points(a, plan)
    ax[-1, 0].set_xlabel("t [s]")
    number = PAPER_FIGURES.get(arm, {}).get(quantity)
    ax[0, 0].set_title(f"{arm}: {title}" + (f" (Fig. {number})" if number else ""))
    return fig


def save_figure(fig: Figure, path: Path, *, overwrite: bool = False) -> Path:
    """Write ``fig`` as a PNG at :data:`DPI`, atomically; an existing file is kept unless ``overwrite``."""
    return atomic_write(
        path, lambda h: fig.savefig(h, format="png", dpi=DPI), parameter="out", overwrite=overwrite, binary=True
    )


def clothoid_companion(plan: Plan) -> Plan:
    """The same corner and loop radius with clothoid transitions (default length min(R, Rβ/2)): the loop that
    keeps the acceleration continuous. ``plan`` is the paper's loop (:class:`InvalidInput` for another plan)."""
    companion = plan.clothoid_companion
    if companion is None:
        raise InvalidInput(
            "plan",
            "a polyline has no paper corner to give clothoid transitions",
            "the paper's three-point loop (plan_loop)",
        )
    return companion


def fig_accelerations_clothoid(plan: Plan, dt: float) -> Figure:
    """Fig. 7's companion: the acceleration of :func:`clothoid_companion` (no jump at T1, T2)."""
    companion = clothoid_companion(plan)
    samples = companion.sample_uniform(dt)
    L = companion.corners[0].geometry["clothoid_length"]
    title = f"Acceleration, loop with clothoid transitions (L = {L * 1e3:.3g} mm; Fig. 7 companion)"
    return _vector_figure(companion, samples, samples.acceleration, "a", "acceleration", "m/s²", title)


def plan_figures(plan: Plan, samples: CartesianSamples) -> dict[str, Figure]:
    """Every Cartesian figure, by file stem; for the paper's loop also Fig. 7's clothoid companion."""
    figures = {
        "fig04_path": fig_path(plan, samples),
        "fig05_positions": fig_positions(plan, samples),
        "fig06_velocities": fig_velocities(plan, samples),
        "fig07_accelerations": fig_accelerations(plan, samples),
        "tool_jerk": fig_jerk(plan, samples),
    }
    if plan.clothoid_companion is not None:  # the paper's corner
        dt = float(np.median(np.diff(samples.t))) if len(samples) > 1 else plan.duration / 1000
        figures["fig07_accelerations_clothoid"] = fig_accelerations_clothoid(plan, dt)
    return figures
