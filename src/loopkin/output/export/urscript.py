"""A solved joint motion as a URScript program for a Universal Robots arm: a ``movej`` to the start pose, then the
joint positions streamed with ``servoj`` at the e-Series controller rate (500 Hz).

The program (see :func:`urscript_program`)::

    def loopkin_<arm>():
      textmsg("loopkin: ...")
      movej([q0], a=MOVEJ_ACCELERATION, v=MOVEJ_SPEED)
      servoj([q1], t=0.002, lookahead_time=..., gain=...)     one line per 2 ms step
      ...
      stopj(STOP_ACCELERATION)
    end

Sampling: the motion must be the arm solved on the plan at t_k = k · 2 ms and the end time t_e
(:func:`loopkin.output.export.resample` with :data:`SERVO_PERIOD`): every ``servoj`` target is an exact solve of
the plan, not an interpolation. ``movej`` goes to the pose at t_0 = 0 (where the plan is at rest); each
``servoj`` then blocks for ``t`` = 2 ms, so target k ≥ 1 is commanded over (t_{k-1}, t_k]; the last step
(t_e - n · 2 ms < 2 ms) is commanded over a full 2 ms too — the plan ends at rest (q̇ = q̈ = 0 at E), so this
shifts nothing but the final hold by under 2 ms.

Parameters (UR's URScript manual gives the ranges): ``lookahead_time`` 0.03-0.2 s smooths the target and delays
it by about that much; ``gain`` 100-2000 is the proportional gain. The plan is already smooth (C² with bounded
jerk) and sampled at the controller rate, so :data:`LOOKAHEAD_TIME` is short (0.05 s: little lag, the delay a
tracking controller needs to stay smooth) and :data:`GAIN` mid-range (500, stiffer than the 300 most examples
use). These were chosen from the manual, not measured on a robot (none was available).

Joint order and signs: UR controllers order joints base, shoulder, elbow, wrist 1, wrist 2, wrist 3, and the
URDFs of ``ur_description`` (which example-robot-data ships) name them :data:`UR_JOINTS` in that order with the
controller's zero pose and signs. :func:`check_ur_conventions` checks that, before a program is written, by
comparing the URDF's forward kinematics (frame ``base`` to ``tool0``) with UR's published DH parameters
(:data:`UR_DH`) at fixed configurations.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from types import MappingProxyType

import numpy as np
import pinocchio as pin

from loopkin.errors import InvalidInput, JointLimitExceeded, LoopkinError
from loopkin.inputs import FloatArray
from loopkin.joint_motion import JointTrajectory
from loopkin.limits import JointLimits
from loopkin.pipeline import ArmSolution

#: The e-Series controller period [s] (500 Hz): the ``t`` of every ``servoj``.
SERVO_PERIOD = 0.002
#: ``servoj`` look-ahead [s] (UR allows 0.03-0.2).
LOOKAHEAD_TIME = 0.05
#: ``servoj`` proportional gain (UR allows 100-2000).
GAIN = 500.0
#: The ``movej`` to the start pose: joint speed [rad/s] and acceleration [rad/s²], about half of PolyScope's
#: defaults (60 °/s, 80 °/s²), slow enough to stop on a protective stop and to watch.
MOVEJ_SPEED = 0.5
MOVEJ_ACCELERATION = 0.5
#: ``stopj`` deceleration after the last target [rad/s²] (the plan ends at rest, so it only leaves servo mode).
STOP_ACCELERATION = 2.0
#: UR's joint order, as ``ur_description`` names the joints.
UR_JOINTS = (
    "shoulder_pan_joint",
    "shoulder_lift_joint",
    "elbow_joint",
    "wrist_1_joint",
    "wrist_2_joint",
    "wrist_3_joint",
)

#: UR's DH parameters [m] (d1, a2, a3, d4, d5, d6; α = π/2, 0, 0, π/2, -π/2, 0) of the CB3 arms, from Universal
#: Robots' "DH parameters for calculations of kinematics and dynamics" — the controller's own kinematics.
UR_DH: Mapping[str, tuple[float, float, float, float, float, float]] = MappingProxyType(
    {
        "ur3": (0.1519, -0.24365, -0.21325, 0.11235, 0.08535, 0.0819),
        "ur5": (0.089159, -0.425, -0.39225, 0.10915, 0.09465, 0.0823),
        "ur10": (0.1273, -0.612, -0.5723, 0.163941, 0.1157, 0.0922),
    }
)
_DH_ALPHA = (np.pi / 2, 0.0, 0.0, np.pi / 2, -np.pi / 2, 0.0)
#: How far the URDF's tool0 may be from UR's DH forward kinematics [m, and rotation-matrix entries]: the URDFs
#: carry the DH numbers to 5-6 digits; ur5/ur10 of example-robot-data agree to ~1e-11.
TOL_CONVENTIONS = 1e-6
#: Configurations the conventions are compared at (fixed, seeded: every run checks the same ones).
CONVENTION_SAMPLES = 16


class NotAUniversalRobot(LoopkinError):
    """URScript was asked for an arm whose model does not follow a UR controller's joints and kinematics."""

    def __init__(self, arm: str, problem: str) -> None:
        choices = ", ".join(UR_DH)
        super().__init__(f"arm: {arm} {problem}; URScript needs a UR arm ({choices})", parameter="arm")
        self.arm = arm
        self.problem = problem


@dataclass(frozen=True)
class ServoParameters:
    """``servoj``'s ``t`` [s], ``lookahead_time`` [s] and ``gain`` [1]; ranges checked against UR's manual."""

    t: float = SERVO_PERIOD
    lookahead_time: float = LOOKAHEAD_TIME
    gain: float = GAIN

    def __post_init__(self) -> None:
        if not (np.isfinite(self.t) and self.t >= SERVO_PERIOD):
            raise InvalidInput("t", f"{self.t!r} s", f"a servo period >= {SERVO_PERIOD} s (one e-Series cycle)")
        if not 0.03 <= self.lookahead_time <= 0.2:
            raise InvalidInput("lookahead_time", f"{self.lookahead_time!r} s", "0.03-0.2 s (UR's range)")
        if not 100.0 <= self.gain <= 2000.0:
            raise InvalidInput("gain", f"{self.gain!r}", "100-2000 (UR's range)")


def dh_tool_poses(dh: tuple[float, ...], q: FloatArray) -> FloatArray:
    """(N, 4, 4) base→tool flange of UR's standard DH chain at joint angles ``q`` (N, 6) [rad]."""
    d1, a2, a3, d4, d5, d6 = dh
    d, a = (d1, 0.0, 0.0, d4, d5, d6), (0.0, a2, a3, 0.0, 0.0, 0.0)
    poses = np.tile(np.eye(4), (q.shape[0], 1, 1))
    for i in range(6):
        ct, st = np.cos(q[:, i]), np.sin(q[:, i])
        ca, sa = np.cos(_DH_ALPHA[i]), np.sin(_DH_ALPHA[i])
        link = np.zeros((q.shape[0], 4, 4))
        link[:, 0] = np.stack([ct, -st * ca, st * sa, a[i] * ct], axis=1)
        link[:, 1] = np.stack([st, ct * ca, -ct * sa, a[i] * st], axis=1)
        link[:, 2, 1:] = (sa, ca, d[i])
        link[:, 3, 3] = 1.0
        poses = poses @ link
    return poses


def check_ur_conventions(arm: str, model: pin.Model, joint_names: tuple[str, ...], ur: str) -> float:
    """Check that ``model`` is UR arm ``ur`` as its controller sees it: joints :data:`UR_JOINTS` in that order, all
    revolute, and FK from frame ``base`` to ``tool0`` equal to UR's DH chain (:data:`UR_DH`) within
    :data:`TOL_CONVENTIONS` at :data:`CONVENTION_SAMPLES` configurations. Returns the largest difference; raises
    :class:`NotAUniversalRobot` otherwise."""
    if ur not in UR_DH:
        raise NotAUniversalRobot(arm, "is not a UR arm")
    if tuple(joint_names) != UR_JOINTS or model.nq != 6 or model.nv != 6:
        raise NotAUniversalRobot(arm, f"has joints {list(joint_names)}, not UR's {list(UR_JOINTS)} in that order")
    for frame in ("base", "tool0"):
        if not model.existFrame(frame):
            raise NotAUniversalRobot(arm, f"has no frame {frame!r} (ur_description's controller frames)")
    q = np.random.default_rng(20140).uniform(-np.pi, np.pi, (CONVENTION_SAMPLES, 6))
    data = model.createData()
    base, tool = model.getFrameId("base"), model.getFrameId("tool0")
    urdf = np.empty((CONVENTION_SAMPLES, 4, 4))
    for k, qk in enumerate(q):
        pin.framesForwardKinematics(model, data, qk)
        urdf[k] = (data.oMf[base].inverse() * data.oMf[tool]).homogeneous
    error = float(np.abs(urdf - dh_tool_poses(UR_DH[ur], q)).max())
    if not error <= TOL_CONVENTIONS:
        raise NotAUniversalRobot(
            arm,
            f"URDF kinematics differ from {ur}'s DH parameters by {error:.3g} "
            f"(> {TOL_CONVENTIONS:g}; joint signs, zero pose or link lengths)",
        )
    return error


def check_servo_motion(motion: JointTrajectory, limits: JointLimits, period: float, arm: str = "the arm") -> None:
    """Refuse a motion a UR cannot be streamed: not sampled every ``period`` [s] from 0 (the last step may be
    shorter), or with a joint outside its position range or beyond its velocity or acceleration limit
    (:class:`JointLimitExceeded`; limits that are ``inf`` are not known and not checked)."""
    t = motion.t
    steps = np.diff(t)
    # 1e-9 s: the sample times are k · period computed in floats; anything larger is another sampling.
    if (
        t.size < 2
        or abs(t[0]) > 1e-9
        or np.abs(steps[:-1] - period).max(initial=0.0) > 1e-9
        or not (0.0 < steps[-1] <= period + 1e-9)
    ):
        raise InvalidInput(
            "motion",
            f"samples are not every {period:g} s from t = 0",
            f"the plan solved at times k · {period:g} s and t_e",
        )
    values = {"position": motion.q, "velocity": motion.qd, "acceleration": motion.qdd}
    violation = limits.first_violation(t, values)
    if violation is not None:
        v = violation
        raise JointLimitExceeded(
            arm=arm, joint=v.joint, quantity=v.quantity, sample=v.sample, t=v.t, value=v.value, limit=v.limit
        )


def _vector(q: FloatArray) -> str:
    """A URScript list of floats, each written so that it parses back to the same double (``repr``)."""
    return "[" + ", ".join(repr(float(x)) for x in q) + "]"


def urscript_program(
    motion: JointTrajectory,
    limits: JointLimits,
    *,
    name: str,
    arm: str = "the arm",
    servo: ServoParameters | None = None,
    movej_speed: float = MOVEJ_SPEED,
    movej_acceleration: float = MOVEJ_ACCELERATION,
    comment: str = "",
) -> str:
    """The URScript program streaming ``motion`` (a UR arm's 6 joints in :data:`UR_JOINTS` order, solved every
    ``servo.t`` seconds, see the module docstring), after :func:`check_servo_motion` against ``limits``.

    ``name`` names the program (letters, digits, ``_``), ``arm`` the arm in errors; ``comment`` goes into the
    header comment.
    """
    servo = ServoParameters() if servo is None else servo
    if motion.q.shape[1] != 6:
        raise InvalidInput("motion", f"{motion.q.shape[1]} joints", "the 6 joints of a UR arm")
    if not name.replace("_", "").isalnum() or not name.isascii():
        raise InvalidInput("name", repr(name), "a program name of ASCII letters, digits and _")
    for parameter, value, bound in (
        ("movej_speed", movej_speed, limits.velocity),
        ("movej_acceleration", movej_acceleration, limits.acceleration),
    ):
        if not (np.isfinite(value) and 0.0 < value <= float(np.min(bound))):
            raise InvalidInput(
                parameter, f"{value!r}", f"a positive value within every joint's limit ({float(np.min(bound)):g})"
            )
    check_servo_motion(motion, limits, servo.t, arm)
    q = motion.q
    peak_qd, peak_qdd = np.abs(motion.qd).max(axis=0), np.abs(motion.qdd).max(axis=0)
    header = [
        "# loopkin export --format urscript" + (f": {comment}" if comment else ""),
        f"# joints (UR order): {', '.join(UR_JOINTS)} [rad]",
        f"# movej to the plan at t = 0, then {len(q) - 1} servoj targets: the plan solved at k * {servo.t:g} s "
        f"(k >= 1) and t_e = {motion.t[-1]:.9g} s",
        f"# servoj t={servo.t:g} s, lookahead_time={servo.lookahead_time:g} s, gain={servo.gain:g}; movej "
        f"v={movej_speed:g} rad/s, a={movej_acceleration:g} rad/s^2",
        "# peak |qd| [rad/s]: "
        + ", ".join(f"{x:.4g}" for x in peak_qd)
        + "; limits: "
        + ", ".join(f"{x:.4g}" for x in limits.velocity),
        "# peak |qdd| [rad/s^2]: "
        + ", ".join(f"{x:.4g}" for x in peak_qdd)
        + "; limits: "
        + ", ".join(f"{x:.4g}" for x in limits.acceleration),
    ]
    servo_args = f"t={servo.t!r}, lookahead_time={servo.lookahead_time!r}, gain={servo.gain!r}"
    body = [
        '  textmsg("loopkin: movej to the start pose")',
        f"  movej({_vector(q[0])}, a={movej_acceleration!r}, v={movej_speed!r})",
        f'  textmsg("loopkin: streaming {len(q) - 1} servoj targets")',
        *(f"  servoj({_vector(qk)}, {servo_args})" for qk in q[1:]),
        f"  stopj({STOP_ACCELERATION!r})",
        '  textmsg("loopkin: done")',
    ]
    return "\n".join([*header, f"def {name}():", *body, "end", ""])


def write_urscript(
    path: Path,
    solution: ArmSolution,
    *,
    ur: str,
    limits: JointLimits | None = None,
    servo: ServoParameters | None = None,
    overwrite: bool = False,
) -> Path:
    """Check ``solution``'s arm against UR arm ``ur`` (:func:`check_ur_conventions`) and write the program of its
    motion (:func:`urscript_program`, against ``limits``, default the arm's) to ``path`` atomically."""
    from loopkin.output.files import atomic_write_text

    arm = solution.arm
    check_ur_conventions(arm.name, arm.model, arm.joint_names, ur)
    limits = arm.limits if limits is None else limits
    program = urscript_program(
        solution.motion,
        limits,
        name=f"loopkin_{ur}",
        arm=arm.name,
        servo=servo,
        comment=f"{arm.name}, branch {solution.branch}",
    )
    return atomic_write_text(path, program, parameter="out", overwrite=overwrite)
