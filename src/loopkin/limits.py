"""Joint limits as one object that every consumer reads: the limit check of ``solve``, the fastest feasible speed,
the figures' limit lines and the service.

A :class:`JointLimits` holds, per joint (in the model's velocity order, ``nv`` entries), the position range and the
symmetric bounds on velocity, acceleration, jerk and effort. A bound that is not known is ``inf`` (never checked).
Position limits are per configuration coordinate of one-DoF joints; for joints whose ``nq`` differs from ``nv``
(continuous joints stored as cos/sin) the position range is ``-inf … inf``.

Where the numbers come from: the URDF (position, velocity, effort), then a **limits file** per arm shipped with
loopkin (``loopkin/limit_files/<arm>.toml``: acceleration and jerk where the manufacturer publishes them, each
source stated in the file), then optionally a user's file (``--limits FILE``). A later source replaces the values
it gives and keeps the others. A limits file is TOML with one table per joint::

    source = "where the numbers come from"        # optional, free text
    [sources]                                     # optional: per quantity, where its values come from
    acceleration = "Franka Control Interface docs, 'Limits for Panda'"
    [joints.panda_joint1]                         # one table per joint, keys from QUANTITIES and lower/upper
    velocity = 2.175        # [rad/s]  (SI units throughout; inf = not limited)
    acceleration = 15.0     # [rad/s²]
    jerk = 7500.0           # [rad/s³]
"""

from __future__ import annotations

import dataclasses
import math
import tomllib
from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin

from loopkin.errors import InvalidInput
from loopkin.inputs import FloatArray, require_shape

#: The quantities a joint can be limited in, in the order the limit check looks at them.
QUANTITIES = ("position", "velocity", "acceleration", "jerk", "effort")
#: The keys a joint's table in a limits file may hold (SI units: rad or m, per second to the power of the order).
FILE_KEYS = ("lower", "upper", "velocity", "acceleration", "jerk", "effort")


@dataclass(frozen=True)
class Violation:
    """The first sample where a joint leaves its limits: ``sample`` index, time ``t`` [s], ``value`` and ``limit``
    (the bound it crossed, signed)."""

    joint: str
    quantity: str
    sample: int
    t: float
    value: float
    limit: float


@dataclass(frozen=True)
class JointLimits:
    """Limits of ``names`` (nv joints): ``lower``/``upper`` positions (nv,) [rad or m]; ``velocity`` (nv,)
    [rad/s or m/s], ``acceleration`` [rad/s² or m/s²], ``jerk`` [rad/s³ or m/s³], ``effort`` [N·m or N], each a
    symmetric bound ±value (``inf`` where unknown). ``sources`` says where each quantity came from."""

    names: tuple[str, ...]
    lower: FloatArray
    upper: FloatArray
    velocity: FloatArray
    acceleration: FloatArray
    jerk: FloatArray
    effort: FloatArray
    sources: Mapping[str, str] = field(default_factory=dict)

    def __post_init__(self) -> None:
        n = len(self.names)
        for name in ("lower", "upper", *QUANTITIES[1:]):
            require_shape(f"JointLimits.{name}", getattr(self, name), (n,))

    @classmethod
    def from_model(cls, model: pin.Model, names: tuple[str, ...] | None = None) -> JointLimits:
        """Position, velocity and effort limits as the URDF gives them (Pinocchio's model); acceleration and jerk
        unknown (``inf``)."""
        nv = model.nv
        lower, upper = np.full(nv, -np.inf), np.full(nv, np.inf)
        joint_names = []
        for j in range(1, model.njoints):
            joint = model.joints[j]
            joint_names.append(model.names[j])
            if joint.nq == joint.nv == 1:
                lower[joint.idx_v] = model.lowerPositionLimit[joint.idx_q]
                upper[joint.idx_v] = model.upperPositionLimit[joint.idx_q]
        unknown = np.full(nv, np.inf)
        return cls(
            names=tuple(joint_names) if names is None else tuple(names),
            lower=lower,
            upper=upper,
            velocity=np.array(model.velocityLimit, dtype=float),
            acceleration=unknown.copy(),
            jerk=unknown.copy(),
            effort=np.array(model.effortLimit, dtype=float),
            sources={"position": "URDF", "velocity": "URDF", "effort": "URDF"},
        )

    def bounds(self, quantity: str) -> tuple[FloatArray, FloatArray]:
        """(nv,) lower and upper bound of ``quantity`` (one of :data:`QUANTITIES`)."""
        if quantity == "position":
            return self.lower, self.upper
        bound: FloatArray = getattr(self, quantity)
        return -bound, bound

    def first_violation(self, t: FloatArray, values: Mapping[str, FloatArray]) -> Violation | None:
        """The first violation over ``values`` (quantity → (N, nv) per sample), quantities in :data:`QUANTITIES`
        order, or None when every sample is within every limit."""
        for quantity in QUANTITIES:
            if quantity not in values:
                continue
            x = values[quantity]
            low, high = self.bounds(quantity)
            if (low == -np.inf).all() and (high == np.inf).all():
                continue  # not limited: no value (NaN neither) lies outside (-inf, inf)
            bad = (x < low) | (x > high)
            if bad.any():
                i, j = np.argwhere(bad)[0]
                value = float(x[i, j])
                limit = float(low[j] if value < low[j] else high[j])
                return Violation(self.names[j], quantity, int(i), float(t[i]), value, limit)
        return None

    def merged(self, table: LimitsTable) -> JointLimits:
        """These limits with the values ``table`` gives replacing ours (the others kept); ``sources`` updated."""
        unknown = sorted(set(table.joints) - set(self.names))
        if unknown:
            raise InvalidInput(
                "limits",
                f"{table.origin} names joint(s) {', '.join(unknown)} that the arm lacks",
                f"joints among {', '.join(self.names)}",
            )
        arrays = {key: np.array(getattr(self, key), dtype=float) for key in FILE_KEYS}
        sources = dict(self.sources)
        for joint, values in table.joints.items():
            j = self.names.index(joint)
            for key, value in values.items():
                arrays[key][j] = value
                quantity = "position" if key in ("lower", "upper") else key
                sources[quantity] = table.sources.get(quantity, table.origin)
        bad = np.flatnonzero(arrays["lower"] >= arrays["upper"])
        if bad.size:
            j = int(bad[0])
            raise InvalidInput(
                "limits",
                f"joint {self.names[j]} has lower {arrays['lower'][j]:g} >= upper "
                f"{arrays['upper'][j]:g} after merging {table.origin}",
                "lower < upper",
            )
        return dataclasses.replace(
            self,
            lower=arrays["lower"],
            upper=arrays["upper"],
            velocity=arrays["velocity"],
            acceleration=arrays["acceleration"],
            jerk=arrays["jerk"],
            effort=arrays["effort"],
            sources=sources,
        )

    def items(self) -> Iterator[tuple[str, FloatArray, FloatArray]]:
        """(quantity, lower, upper) for every quantity."""
        for quantity in QUANTITIES:
            yield (quantity, *self.bounds(quantity))


@dataclass(frozen=True)
class LimitsTable:
    """The contents of one limits file: ``joints`` maps joint name → {key in :data:`FILE_KEYS`: value [SI]};
    ``sources`` maps quantity → where its values come from; ``origin`` names the file."""

    joints: Mapping[str, Mapping[str, float]]
    sources: Mapping[str, str]
    origin: str
    #: The file's ``arm`` key: the arm it is for (None: not said).
    arm: str | None = None


def _number(origin: str, where: str, value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise InvalidInput("limits", f"{origin}: {where} is {value!r}", "a number (SI units; inf = not limited)")
    number = float(value)
    if math.isnan(number):
        raise InvalidInput("limits", f"{origin}: {where} is nan", "a number (SI units; inf = not limited)")
    return number


def parse_limits(text: str, origin: str) -> LimitsTable:
    """Read a limits file's TOML ``text`` (``origin`` names it in errors); see the module docstring for the form."""
    try:
        document = tomllib.loads(text)
    except tomllib.TOMLDecodeError as error:
        raise InvalidInput("limits", f"{origin} is not valid TOML ({error})", "a TOML limits file") from None
    extra = sorted(set(document) - {"source", "sources", "joints", "arm"})
    if extra:
        raise InvalidInput(
            "limits",
            f"{origin} has unknown top-level key(s) {', '.join(extra)}",
            "only arm, source, [sources] and [joints.NAME] tables",
        )
    joints_doc = document.get("joints", {})
    sources_doc = document.get("sources", {})
    if not isinstance(joints_doc, dict) or not isinstance(sources_doc, dict):
        raise InvalidInput("limits", f"{origin}: joints and sources must be tables", "[joints.NAME], [sources]")
    joints: dict[str, dict[str, float]] = {}
    for joint, values in joints_doc.items():
        if not isinstance(values, dict):
            raise InvalidInput("limits", f"{origin}: joints.{joint} is not a table", f"[joints.{joint}] with keys")
        unknown = sorted(set(values) - set(FILE_KEYS) - {"source", "note"})
        if unknown:
            raise InvalidInput(
                "limits",
                f"{origin}: joints.{joint} has unknown key(s) {', '.join(unknown)}",
                f"keys among {', '.join(FILE_KEYS)}",
            )
        parsed = {key: _number(origin, f"joints.{joint}.{key}", values[key]) for key in FILE_KEYS if key in values}
        for key, value in parsed.items():
            if key not in ("lower", "upper") and not value > 0.0:
                raise InvalidInput(
                    "limits", f"{origin}: joints.{joint}.{key} is {value:g}", "a bound > 0 (inf = not limited)"
                )
        joints[joint] = parsed
    sources = {str(k): str(v) for k, v in sources_doc.items()}
    unknown_sources = sorted(set(sources) - set(QUANTITIES))
    if unknown_sources:
        raise InvalidInput(
            "limits",
            f"{origin}: [sources] names {', '.join(unknown_sources)}",
            f"quantities among {', '.join(QUANTITIES)}",
        )
    arm = document.get("arm")
    if arm is not None and not isinstance(arm, str):
        raise InvalidInput("limits", f"{origin}: arm is {arm!r}", "the arm's name as a string")
    return LimitsTable(joints=joints, sources=sources, origin=origin, arm=arm)


def read_limits_file(path: Path | str) -> LimitsTable:
    """Parse the limits file at ``path``; a missing or unreadable file is an :class:`InvalidInput` on ``limits``."""
    import stat

    path = Path(path)
    try:
        mode = path.stat().st_mode
        if not stat.S_ISREG(mode):  # a FIFO would block the read for ever, a device never end
            kind = "a directory" if stat.S_ISDIR(mode) else "a FIFO" if stat.S_ISFIFO(mode) else "not a regular file"
            raise InvalidInput("limits", f"{path} is {kind}", "a regular TOML file")
        text = path.read_text(encoding="utf-8")
    except OSError as error:
        raise InvalidInput("limits", f"cannot read {path} ({error.strerror})", "a readable TOML file") from None
    except UnicodeDecodeError:
        raise InvalidInput("limits", f"{path} is not UTF-8 text", "a TOML limits file") from None
    return parse_limits(text, str(path))


def shipped_limits(arm: str) -> LimitsTable | None:
    """The limits file loopkin ships for ``arm`` (``loopkin/limit_files/<arm>.toml``), or None if there is none."""
    resource = resources.files("loopkin") / "limit_files" / f"{arm}.toml"
    if not resource.is_file():
        return None
    return parse_limits(resource.read_text(encoding="utf-8"), f"limit_files/{arm}.toml")


def arm_limits(
    arm: str, model: pin.Model, names: tuple[str, ...] | None = None, extra: Path | str | LimitsTable | None = None
) -> JointLimits:
    """The limits of ``arm``: its URDF's (``model``), merged with the shipped limits file, then with ``extra`` (a
    limits file, or a table already read)."""
    limits = JointLimits.from_model(model, names)
    shipped = shipped_limits(arm)
    if shipped is not None:
        limits = limits.merged(shipped)
    if extra is not None:
        table = extra if isinstance(extra, LimitsTable) else read_limits_file(extra)
        if arm and table.arm is not None and table.arm != arm:  # your own URDF (arm ""): not checked
            raise InvalidInput(
                "limits",
                f"{table.origin} is for arm {table.arm!r}, not {arm}",
                f"a limits file for {arm} (arm = {arm!r}, or no arm key)",
            )
        limits = limits.merged(table)
    return limits
