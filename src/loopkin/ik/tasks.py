"""IK as tasks on a configuration (after pink's ``Configuration`` and ``Task.compute_error/compute_jacobian``; the
solvers' kinematics object is :class:`loopkin.ik.kinematics.TaskKinematics`).

A :class:`ToolTask` says what the tool frame must do along the path and how redundancy is resolved:

- ``fixed`` (6 rows): position and orientation. Error ``[p* - p; log3(R* Rᵀ)]`` (the SE(3) error in the
  LOCAL_WORLD_ALIGNED frame: world-aligned axes at the tool origin), Jacobian the 6×nv LWA frame Jacobian.
- ``axis`` (5 rows): position and the tool z axis. Error ``[p* - p; X*ᵀ (z × z*); Y*ᵀ (z × z*)]`` with X*, Y*
  the target's other two axes; Jacobian ``[J_v; X*ᵀ J_ω; Y*ᵀ J_ω]``. The spin about z is free.
- ``free`` (3 rows): position only (the paper's task).

**Redundancy rule.** An arm with nv joints and a task of k < nv rows holds nv - k named joints (``held``, from the
arm's ordered preference list) at their home values: a posture task whose rows are the selection S of those joints.
The stacked system ``J_aug = [P J; S]`` is square (nv × nv), so q(t) is the solution of the square equations
``task(q) = target(t), S (q - q_home) = 0`` on the branch continued from the first sample, whatever the solver's
history or the sampling step, and ``q̇ = J_aug⁻¹ [P V; 0]``, ``q̈ = J_aug⁻¹ ([P A; 0] - [P J̇ q̇; 0])`` are its exact
time derivatives (V = [v; ω], A = [a; α] the tool's LWA velocity and classical acceleration; the held rows stay 0).
The held joints are those whose motion the task needs least (a 7-DoF arm holds its upper-arm roll; ``axis`` also
holds the last wrist joint, whose axis is the tool z axis).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import pinocchio as pin

from loopkin.arms.base import Arm
from loopkin.errors import InvalidInput
from loopkin.geometry import plane_corner
from loopkin.inputs import FloatArray

ORIENTATION_MODES = ("fixed", "axis", "free")
#: Rows of each mode's task.
TASK_ROWS = {"fixed": 6, "axis": 5, "free": 3}


def _rotation(parameter: str, value: Any) -> FloatArray:
    R = np.asarray(value, dtype=float)
    # 1e-9: a rotation built from floats is orthonormal to ~1e-15; anything worse was not meant as a rotation.
    if R.shape != (3, 3) or not np.all(np.isfinite(R)) or not np.allclose(R.T @ R, np.eye(3), atol=1e-9):
        raise InvalidInput(parameter, "not a finite 3×3 rotation matrix", "R with RᵀR = I, det R = 1")
    if np.linalg.det(R) < 0.0:
        raise InvalidInput(parameter, "the matrix is a reflection (det R < 0)", "a proper rotation, det R = 1")
    return R


@dataclass(frozen=True)
class ToolTask:
    """The tool task of one arm along a path. ``mode``: one of :data:`ORIENTATION_MODES`; ``rotation`` (3, 3): the
    target orientation base_R_tool (its z column is the ``axis`` target; unused for ``free``); ``held``: velocity
    indices of the joints held at ``home`` (nq,) (the redundancy rule); ``held_q``: their configuration indices.
    """

    mode: str
    rotation: FloatArray
    held: tuple[int, ...]
    held_q: tuple[int, ...]
    home: FloatArray
    nv: int

    def __post_init__(self) -> None:
        if self.mode not in ORIENTATION_MODES:
            raise InvalidInput("orientation", f"unknown mode {self.mode!r}", "one of " + ", ".join(ORIENTATION_MODES))
        if self.rows + len(self.held) != self.nv:
            raise InvalidInput(
                "orientation",
                f"a {self.mode} task ({self.rows} rows) with {len(self.held)} held joint(s) does not fix {self.nv}",
                f"{self.nv - self.rows} held joints",
            )

    @property
    def rows(self) -> int:
        """Task rows k (3, 5 or 6)."""
        return TASK_ROWS[self.mode]

    @property
    def selector(self) -> FloatArray:
        """(k, 6) P: the task rows as combinations of the LWA frame velocity [v; ω]."""
        P = np.zeros((self.rows, 6))
        P[:3, :3] = np.eye(3)
        if self.mode == "fixed":
            P[3:, 3:] = np.eye(3)
        elif self.mode == "axis":
            P[3, 3:], P[4, 3:] = self.rotation[:, 0], self.rotation[:, 1]
        return P

    @property
    def active(self) -> FloatArray:
        """(nv,) mask of the joints the task moves (not held)."""
        mask = np.ones(self.nv, dtype=bool)
        mask[list(self.held)] = False
        return mask

    def error(self, placement: pin.SE3, target: FloatArray) -> FloatArray:
        """(k,) task error at a tool ``placement`` for the position ``target`` (3,) [m]: m, then rad."""
        e_p = target - placement.translation
        if self.mode == "free":
            return np.asarray(e_p, dtype=float)
        R = placement.rotation
        if self.mode == "fixed":
            return np.concatenate([e_p, pin.log3(self.rotation @ R.T)])
        cross = np.cross(R[:, 2], self.rotation[:, 2])
        return np.concatenate([e_p, [cross @ self.rotation[:, 0], cross @ self.rotation[:, 1]]])

    def orientation_error(self, rotation: FloatArray) -> float:
        """Angle [rad] between the tool orientation ``rotation`` (3, 3) and the target (``fixed``: the whole
        rotation; ``axis``: the z axes; ``free``: 0)."""
        if self.mode == "fixed":
            return float(np.linalg.norm(pin.log3(self.rotation.T @ rotation)))
        if self.mode == "axis":
            z, z_t = rotation[:, 2], self.rotation[:, 2]
            return float(math.atan2(np.linalg.norm(np.cross(z, z_t)), float(z @ z_t)))
        return 0.0

    def augmented(self, frame_jacobian: FloatArray) -> FloatArray:
        """(..., nv, nv) J_aug = [P J; S] from LWA frame Jacobians (..., 6, nv)."""
        J = np.asarray(frame_jacobian, dtype=float)
        out = np.zeros((*J.shape[:-2], self.nv, self.nv))
        out[..., : self.rows, :] = np.einsum("kr,...rj->...kj", self.selector, J)
        for row, j in enumerate(self.held):
            out[..., self.rows + row, j] = 1.0
        return out


def held_indices(model: pin.Model, names: Sequence[str]) -> tuple[tuple[int, ...], tuple[int, ...]]:
    """Velocity and configuration indices of the joints ``names`` of ``model``."""
    vs: list[int] = []
    qs: list[int] = []
    for name in names:
        j = model.getJointId(name)
        joint = model.joints[j]
        vs.extend(range(joint.idx_v, joint.idx_v + joint.nv))
        qs.extend(range(joint.idx_q, joint.idx_q + joint.nq))
    return tuple(vs), tuple(qs)


def make_task(
    model: pin.Model, mode: str, rotation: Any, hold_order: Sequence[str], home: Any, held: Sequence[str] | None = None
) -> ToolTask:
    """The :class:`ToolTask` of ``mode`` with target ``rotation`` (base frame), holding the first nv - k joints of
    ``hold_order`` (or exactly ``held``) at ``home``."""
    if mode not in ORIENTATION_MODES:
        raise InvalidInput("orientation", f"unknown mode {mode!r}", "one of " + ", ".join(ORIENTATION_MODES))
    need = model.nv - TASK_ROWS[mode]
    if need < 0:
        raise InvalidInput(
            "orientation",
            f"{mode} needs {TASK_ROWS[mode]} joints, the arm has {model.nv}",
            "orientation free (position only) for this arm",
        )
    names = tuple(hold_order[:need]) if held is None else tuple(held)
    if len(names) != need:
        raise InvalidInput(
            "orientation",
            f"{mode} needs {need} held joint(s), the arm names {len(names)}",
            f"{need} joint names to hold",
        )
    unknown = [n for n in names if not model.existJointName(n)]
    if unknown:
        raise InvalidInput("hold", f"unknown joint(s) {unknown}", "joints of the model")
    vs, qs = held_indices(model, names)
    R = _rotation("orientation", rotation) if mode != "free" else np.eye(3)
    return ToolTask(mode=mode, rotation=R, held=vs, held_q=qs, home=np.array(home, dtype=float), nv=model.nv)


def corner_orientation(B: Any, M: Any, E: Any, base_position: Any) -> FloatArray:
    """The default tool orientation world_R_tool for a corner B, M, E (3,) [m]: z along -n̂, with n̂ the corner
    plane's unit normal oriented upward (n̂·ẑ ≥ 0; for a vertical plane, towards ``base_position``), x along B→M."""
    B, M, E = (np.asarray(v, dtype=float) for v in (B, M, E))
    n = np.cross(M - B, E - M)
    norm = float(np.linalg.norm(n))
    if norm == 0.0:
        raise InvalidInput("M", "B, M and E are collinear", "a corner with a plane")
    n /= norm
    # 1e-12: a plane tilted less than this from vertical is vertical (the sign of n_z is round-off).
    if abs(n[2]) > 1e-12:
        n = n if n[2] > 0 else -n
    elif float(n @ (np.asarray(base_position, dtype=float) - M)) < 0.0:
        n = -n
    z = -n
    x = (M - B) / np.linalg.norm(M - B)
    x = x - (x @ z) * z
    x /= np.linalg.norm(x)
    return np.column_stack([x, np.cross(z, x), z])


@dataclass(frozen=True)
class Orientation:
    """The orientation part of the tool task: ``mode`` (:data:`ORIENTATION_MODES`, None: the arm's default) and
    the target ``rotation`` world_R_tool (3, 3) (None: :func:`corner_orientation` of the path)."""

    mode: str | None = None
    rotation: FloatArray | None = None

    def __post_init__(self) -> None:
        if self.mode is not None and self.mode not in ORIENTATION_MODES:
            raise InvalidInput("orientation", f"unknown mode {self.mode!r}", "one of " + ", ".join(ORIENTATION_MODES))
        if self.rotation is not None:
            object.__setattr__(self, "rotation", _rotation("tool_rpy", self.rotation))

    @classmethod
    def from_rpy(cls, mode: str | None, rpy: Sequence[float]) -> Orientation:
        """Target from roll, pitch, yaw [rad] in the world frame (R = Rz(yaw) Ry(pitch) Rx(roll))."""
        values = np.asarray(rpy, dtype=float)
        if values.shape != (3,) or not np.all(np.isfinite(values)):
            raise InvalidInput("tool_rpy", f"got {rpy!r}", "three finite angles roll,pitch,yaw [rad]")
        return cls(mode, np.asarray(pin.rpy.rpyToMatrix(*values.tolist()), dtype=float))


def path_orientation(points: Any, base_position: Any) -> FloatArray:
    """:func:`corner_orientation` for any path given by points (N, 3) [m] along it: the plane is the best-fit plane
    of the points (its normal the least principal axis; a straight path counts as horizontal), x along the first
    displacement."""
    return corner_orientation(*plane_corner(points), base_position)


def validate_held(arm: Arm, mode: str) -> None:
    """Refuse joints named to hold (``arm.spec.held``) beyond the nv - k that task ``mode`` (k rows) leaves:
    :class:`InvalidInput` (parameter ``hold``) with the number that would fit."""
    held = arm.spec.held
    rows = TASK_ROWS.get(mode, 0)
    free = max(arm.model.nv - rows, 0)
    if len(held) > free:
        raise InvalidInput(
            "hold",
            f"orientation {mode} ({rows} task rows) leaves {arm.name}'s {arm.model.nv} joints "
            f"{free} to hold, {len(held)} named ({', '.join(held)})",
            f"at most {free} joint(s) to hold, or an orientation with fewer rows (axis: 5, free: 3)",
            related=("orientation",),
        )
