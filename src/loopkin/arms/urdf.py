"""Your own arm from a URDF: parse it once per process, lock joints, find the tool frame, refuse what loopkin cannot
drive (a floating or planar base joint, a closed chain, an unknown joint or frame) with one line listing what exists.

Meshes (``package://`` or relative paths) are resolved against the URDF's folder and the ``package_dirs``.
"""

from __future__ import annotations

import contextlib
import functools
import math
import os
import sys
import tempfile
from collections.abc import Callable, Iterator, Mapping, Sequence
from pathlib import Path
from types import MappingProxyType
from typing import Any

import numpy as np
import pinocchio as pin

from loopkin.arms.base import Arm, ArmSpec, aimed_base, build_arm, frame_id
from loopkin.errors import InvalidInput, UnknownName


class UnknownJoint(UnknownName):
    """A joint name (``lock``, ``hold``, ``home``) is not in the model; ``available`` lists its joints."""

    def __init__(self, parameter: str, name: str, available: Sequence[str]) -> None:
        super().__init__(parameter, name, available)
        self.args = (f"{parameter}: unknown joint {name!r}; choose one of: {', '.join(available)}",)


def _is_serial(joint: Any) -> bool:
    """One-DoF revolute (any axis), prismatic, or continuous (cos/sin, nq = 2) joint."""
    return bool(joint.nv == 1 and joint.shortname().startswith(("JointModelR", "JointModelP")))


def _validate_urdf(path: Path) -> None:
    import xml.etree.ElementTree as ET

    try:
        root = ET.parse(path).getroot()
    except (ET.ParseError, OSError) as error:
        raise InvalidInput("urdf", f"{path} is not a readable URDF ({error})", "a URDF file") from None
    children: dict[str, list[str]] = {}
    for joint in root.iter("joint"):
        kind = joint.get("type", "")
        name = joint.get("name", "?")
        if kind in ("floating", "planar"):
            raise InvalidInput(
                "urdf",
                f"joint {name!r} of {path.name} is {kind}: a floating base",
                "a fixed-base serial arm (revolute, continuous, prismatic and fixed joints)",
            )
        child = joint.find("child")
        if child is not None:
            children.setdefault(child.get("link", ""), []).append(name)
    closed = {link: joints for link, joints in children.items() if len(joints) > 1}
    if closed:
        link, joints = next(iter(closed.items()))
        raise InvalidInput(
            "urdf",
            f"link {link!r} of {path.name} has several parent joints {joints}: a closed chain",
            "a tree of links (each link with at most one parent joint)",
        )


@contextlib.contextmanager
def _captured_stderr() -> Iterator[Callable[[], list[str]]]:
    """Point file descriptor 2 at a temporary file while the block runs (C++ libraries write there directly);
    yields a function returning the lines captured."""
    sys.stderr.flush()
    saved = os.dup(2)
    with tempfile.TemporaryFile() as capture:
        lines: list[str] = []
        os.dup2(capture.fileno(), 2)
        try:
            yield lambda: lines
        finally:
            os.dup2(saved, 2)
            os.close(saved)
            capture.seek(0)
            lines.extend(capture.read(1 << 16).decode("utf-8", "replace").splitlines())


def _missing_mesh(urdf: Path, dirs: Sequence[str]) -> str | None:
    """The first visual mesh file of ``urdf`` that is found neither beside it nor under ``dirs`` (None: all are)."""
    import xml.etree.ElementTree as ET

    try:
        root = ET.parse(urdf).getroot()
    except (ET.ParseError, OSError):
        return None
    for mesh in root.iter("mesh"):
        name = mesh.get("filename", "")
        if name.startswith("file://"):
            name = name[len("file://") :]
        if name.startswith("package://"):
            rest = name[len("package://") :]
            candidates = [Path(d) / rest for d in dirs] + [Path(d) / rest.partition("/")[2] for d in dirs]
        else:
            candidates = [Path(name) if Path(name).is_absolute() else urdf.parent / name]
        if name and not any(c.is_file() for c in candidates):
            return mesh.get("filename", "")
    return None


@functools.cache
def parse_urdf(
    path: str, package_dirs: tuple[str, ...] = (), locked: tuple[tuple[str, float], ...] = ()
) -> tuple[pin.Model, pin.GeometryModel]:
    """The model and visual geometry of the URDF at ``path`` with the ``locked`` joints (name, value [rad or m])
    removed by ``pin.buildReducedModel``, parsed once per process. Callers must not modify the result: copy it."""
    urdf = Path(path)
    if not urdf.is_file():
        kind = "a directory" if urdf.is_dir() else "not a regular file" if urdf.exists() else "does not exist"
        raise InvalidInput(
            "urdf", f"{path} {kind}" if kind == "does not exist" else f"{path} is {kind}", "the path of a URDF file"
        )
    _validate_urdf(urdf)
    dirs = [str(urdf.parent), *package_dirs]
    with _captured_stderr() as noise:  # urdfdom and assimp print to the C++ stderr: kept out of the one line
        try:
            model = pin.buildModelFromUrdf(str(urdf))
            visual = pin.buildGeomFromUrdf(model, str(urdf), pin.GeometryType.VISUAL, package_dirs=dirs)
        except (RuntimeError, ValueError) as error:
            failure: Exception | None = error
        else:
            failure = None
    if failure is not None:
        mesh = _missing_mesh(urdf, dirs)
        if mesh is not None:
            raise InvalidInput(
                "urdf",
                f"{urdf.name}: mesh {mesh} not found",
                "meshes that exist (package_dirs for package:// paths)",
                related=("urdf",),
            ) from None
        said = [line.strip() for line in noise() if line.strip()]
        first = str(failure).splitlines()[0] if str(failure) else type(failure).__name__
        detail = said[0] if said else first
        raise InvalidInput(
            "urdf",
            f"{urdf.name} could not be loaded ({detail})",
            "a well-formed URDF whose meshes resolve (package_dirs for package:// paths)",
        ) from None
    for j in range(1, model.njoints):
        joint = model.joints[j]
        lower, upper = model.lowerPositionLimit[joint.idx_q], model.upperPositionLimit[joint.idx_q]
        if joint.nq == 1 and lower > upper:
            raise InvalidInput(
                "urdf",
                f"joint {model.names[j]} of {urdf.name} has lower limit {lower:g} > upper {upper:g}",
                "lower <= upper in each joint's <limit>",
            )
    names = [model.names[j] for j in range(1, model.njoints)]
    bad = [
        (model.names[j], model.joints[j].shortname())
        for j in range(1, model.njoints)
        if not _is_serial(model.joints[j])
    ]
    if bad:
        raise InvalidInput("urdf", f"joints {bad} are not one-DoF joints", "revolute, continuous or prismatic joints")
    if locked:
        unknown = [name for name, _ in locked if name not in names]
        if unknown:
            raise UnknownJoint("lock", unknown[0], names)
        q_ref = pin.neutral(model)
        ids = []
        for name, value in locked:
            j = model.getJointId(name)
            joint = model.joints[j]
            if not math.isfinite(value):
                raise InvalidInput("lock", f"{name}={value!r} is not finite", "JOINT=VALUE with a finite value")
            if joint.nq == 2:  # continuous: cos/sin
                q_ref[joint.idx_q : joint.idx_q + 2] = (math.cos(value), math.sin(value))
            else:
                q_ref[joint.idx_q] = value
            ids.append(j)
        model, (visual,) = pin.buildReducedModel(model, [visual], ids, q_ref)
    return model, visual


def parse_locks(items: Sequence[str]) -> Mapping[str, float]:
    """``JOINT=VALUE`` strings → {joint: value [rad or m]}; :class:`InvalidInput` for a malformed one."""
    out: dict[str, float] = {}
    for item in items:
        name, sep, value = item.partition("=")
        try:
            number = float(value)
        except ValueError:
            number = math.nan
        if not sep or not name or not math.isfinite(number):
            raise InvalidInput("lock", f"{item!r}", "JOINT=VALUE with a finite value [rad or m]")
        out[name] = number
    return MappingProxyType(out)


def home_configuration(model: pin.Model) -> Any:
    """A home for a URDF without one: every joint at the middle of its position range (0 where unbounded)."""
    q = pin.neutral(model)
    for j in range(1, model.njoints):
        joint = model.joints[j]
        if joint.nq == 1:
            lo, hi = model.lowerPositionLimit[joint.idx_q], model.upperPositionLimit[joint.idx_q]
            q[joint.idx_q] = 0.5 * (lo + hi) if np.isfinite(lo) and np.isfinite(hi) else 0.0
    return q


def urdf_spec(
    path: Any,
    tool_frame: str,
    locked: Mapping[str, float] | None = None,
    package_dirs: Sequence[str] = (),
    home: Any = None,
    hold_order: Sequence[str] | None = None,
) -> ArmSpec:
    """The :class:`~loopkin.arms.base.ArmSpec` of your own URDF: tool frame ``tool_frame`` (:class:`UnknownFrame`
    lists the links), ``locked`` joints, ``home`` (nq,) (default: :func:`home_configuration`), ``hold_order`` for
    redundancy (default: the joints from the tool back, so a 7-joint arm holds its last joint for a 6-D task). The
    default base follows :func:`~loopkin.arms.base.aimed_base`; the arm has numerical IK only."""
    urdf = Path(path).resolve()
    locks = tuple((locked or {}).items())
    model, _ = parse_urdf(str(urdf), tuple(str(Path(d).resolve()) for d in package_dirs), locks)
    fid = frame_id(model, tool_frame)
    q_home = home_configuration(model) if home is None else np.asarray(home, dtype=float)
    if q_home.shape != (model.nq,) or not np.all(np.isfinite(q_home)):
        raise InvalidInput("home", f"got shape {q_home.shape}", f"({model.nq},) finite joint positions")
    names = tuple(model.names[j] for j in range(1, model.njoints))
    order = tuple(reversed(names)) if hold_order is None else tuple(hold_order)
    unknown = [n for n in order if n not in names]
    if unknown:
        raise UnknownJoint("hold", unknown[0], names)
    base, placement = aimed_base(model, fid, q_home)
    return ArmSpec(
        name=urdf.stem,
        urdf_path=urdf,
        tool_frame=tool_frame,
        joint_names=names,
        revolute=tuple(not model.joints[j].shortname().startswith("JointModelP") for j in range(1, model.njoints)),
        lengths=MappingProxyType({}),
        branches=("home",),
        default_branch="home",
        default_base=base,
        neutral=tuple(float(v) for v in q_home),
        placement=placement,
        source="urdf",
        locked=MappingProxyType(dict(locks)),
        package_dirs=tuple(str(Path(d).resolve()) for d in package_dirs),
        hold_order=order,
        analytic=None,
        default_orientation="fixed" if model.nv >= 6 else "free",
        limits_source="URDF",
    )


def load_urdf_arm(
    path: Any,
    tool_frame: str,
    locked: Mapping[str, float] | None = None,
    package_dirs: Sequence[str] = (),
    base: pin.SE3 | None = None,
    home: Any = None,
) -> Arm:
    """Your own URDF as a loaded arm, with the numerical IK and the redundancy rule of the registry's arms.

    Parameters
    ----------
    path : str or path-like
        The URDF file. Meshes resolve relative to it and to ``package_dirs``.
    tool_frame : str
        The frame that follows the path (a link or frame of the URDF).
    locked : mapping of str to float, optional
        Joints to fix, with their values [rad or m] (fingers, rails).
    package_dirs : sequence of str
        Folders for ``package://`` mesh paths.
    base : pinocchio.SE3, optional
        world_from_base [m, rad]; default: placed so that the home configuration puts the tool at the centre of
        the paper's corner, turned about the vertical only.
    home : mapping of str to float, optional
        Joints of the home configuration [rad or m] (default: the middle of each joint's range).

    Returns
    -------
    Arm
        The loaded arm, named after the file.

    Raises
    ------
    UnknownFrame
        The tool frame is not in the URDF (the message lists the frames).
    InvalidInput
        The file cannot be read, a joint to lock is unknown, the chain has a floating or planar joint or is
        closed.

    Examples
    --------
    >>> from loopkin.arms.urdf import load_urdf_arm
    >>> arm = load_urdf_arm("examples/my_arm.urdf", "tool")  # from the top of a checkout
    >>> arm.name, arm.model.nv
    ('my_arm', 6)
    """
    spec = urdf_spec(path, tool_frame, locked, package_dirs, home)
    return build_arm(spec, parse_urdf(str(spec.urdf_path), spec.package_dirs, tuple(spec.locked.items())), base)
