"""One arm's solved motion for a controller, by the rules of ``loopkin export``: a rosbag2 folder (MCAP) for ROS 2,
a URScript program (UR arms) or the solve CSV at a controller rate.

:func:`export_to` writes the output at a path (the CLI); :func:`export` gives it as bytes (the service): the CSV and
the URScript as text, the rosbag2 folder as a zip archive of its files. Both solve the arm at the planning period
first with every cross-check and limit check, as ``solve`` does, and write nothing when a check fails
(:class:`ChecksFailed`); URScript and CSV then solve the plan again at their own period (exact resampling,
:mod:`loopkin.output.export`).

Under ``speed_law="fastest"`` (``request.speed``) the plan is the one the law retimed for the arm
(:class:`loopkin.speedlaw.TimedPlan`): the arm is solved and checked at the law's own period
(:data:`loopkin.api.speed.FASTEST_DT` or ``dt`` if finer), which is what the rosbag2 holds; the URScript (its
servo period) and the CSV (``rate``) are the retimed plan sampled exactly at their own period and solved again
there, with the limit check: the controller's rate stays the rate asked for, and its samples are samples of the
motion that was checked at the finer period. A note says the law's cycle time and period.
"""

from __future__ import annotations

import io
import tempfile
import zipfile
from dataclasses import dataclass
from math import inf
from pathlib import Path

from loopkin.api.arms import ArmLoader, default_loader
from loopkin.api.requests import ALL_ARMS, SolveRequest
from loopkin.api.solve import solve
from loopkin.budget import Budget
from loopkin.errors import InvalidInput, LoopkinError
from loopkin.params import PARAMS

#: The formats, in the order ``loopkin export --format`` lists them, and the media type of each as bytes.
MEDIA_TYPES = {"rosbag": "application/zip", "urscript": "text/plain; charset=utf-8", "csv": "text/csv; charset=utf-8"}


def export_media_types() -> dict[str, str]:
    """Format → the media type of :func:`export`'s bytes."""
    return dict(MEDIA_TYPES)


class ChecksFailed(LoopkinError):
    """The arm's solved motion failed cross-checks (``checks``: their names; ``errors``: the largest error of each,
    in its unit); nothing is exported."""

    def __init__(self, arm: str, checks: tuple[str, ...], errors: tuple[float, ...]) -> None:
        super().__init__(
            f"{arm} failed the checks {', '.join(checks)} (see loopkin solve); nothing written", parameter="arm"
        )
        self.arm, self.checks, self.errors = arm, checks, errors


@dataclass(frozen=True)
class ExportResult:
    """What an export wrote: ``path`` (the file or folder; in :func:`export`, where it was made), ``summary`` (the
    line ``loopkin export`` prints), ``notes`` (what was not checked, one line each), and ``content``: the bytes of
    the output (:func:`export` only; the rosbag2 folder as a zip), of type ``media_type``."""

    path: Path
    summary: str
    notes: tuple[str, ...] = ()
    content: bytes = b""
    media_type: str = ""


def check_export(
    request: SolveRequest, format: str, *, rate: float | None = None, start_time: int | None = None
) -> None:
    """The rules of an export that need no solving: one arm, a known ``format``; ``rate`` [Hz] with csv (and only
    there), ``start_time`` [ns since the epoch] with rosbag only; URScript on UR arms only."""
    from loopkin.output.export import FORMATS
    from loopkin.output.export.urscript import UR_DH

    if format not in FORMATS:
        raise InvalidInput("format", f"unknown format {format!r}", PARAMS["format"].expected)
    if request.arm == ALL_ARMS and request.urdf is None:
        raise InvalidInput("arm", "an export holds one arm", "arm NAME")
    if rate is not None and format != "csv":
        raise InvalidInput(
            "rate", f"rate does not apply to {format}", "rate together with format csv", related=("format",)
        )
    if format == "csv" and rate is None:
        raise InvalidInput("rate", "the CSV needs a controller rate", "rate HZ with format csv", related=("format",))
    if start_time is not None and format != "rosbag":
        raise InvalidInput(
            "start_time",
            f"start_time does not apply to {format}",
            "start_time together with format rosbag",
            related=("format",),
        )
    if format == "urscript" and request.arm not in UR_DH:
        raise InvalidInput("arm", f"URScript runs on UR arms only, not {request.arm}", f"arm one of {', '.join(UR_DH)}")


def export_to(
    path: Path,
    request: SolveRequest,
    format: str,
    *,
    rate: float | None = None,
    start_time: int | None = None,
    lookahead_time: float | None = None,
    gain: float | None = None,
    overwrite: bool = False,
    load: ArmLoader = default_loader,
    max_samples: int | None = None,
    budget: Budget | None = None,
) -> ExportResult:
    """Solve ``request`` (one arm, every check) and write it in ``format`` at ``path`` atomically.

    Parameters
    ----------
    path : Path
        The file to write (a folder for ``rosbag``); an existing output is refused unless ``overwrite``.
    request : SolveRequest
        The path and the one arm to solve (``arm`` a registry name or alias, or ``urdf``).
    format : str
        ``"rosbag"`` (rosbag2 folder, MCAP), ``"urscript"`` (servoj program, UR arms only) or ``"csv"``.
    rate : float, optional
        The CSV's controller rate [Hz] (``csv`` only, and required there).
    start_time : int, optional
        The bag's plan time 0 [ns since the epoch] (``rosbag`` only; default
        :data:`loopkin.output.export.rosbag.DEFAULT_START_NS`).
    lookahead_time, gain : float, optional
        URScript's servoj ``lookahead_time`` [s] and ``gain`` (default 0.05 s and 500).
    overwrite : bool
        Replace an existing output (only one of the same kind).
    load, max_samples, budget
        As for :func:`loopkin.api.solve` (the budget also bounds the CSV's resampling at ``rate``:
        :meth:`loopkin.budget.Budget.check_rate`).

    Returns
    -------
    ExportResult
        Where it was written and the line ``loopkin export`` prints (``content`` empty).

    Raises
    ------
    InvalidInput
        A rule of :func:`check_export` (one arm, rate with csv, start_time with rosbag, UR arms for URScript).
    ChecksFailed
        A cross-check of the solved motion failed; nothing is written.
    loopkin.errors.OutputExists
        ``path`` exists and ``overwrite`` is false.
    """
    from loopkin.output.export import resample, same_solver

    check_export(request, format, rate=rate, start_time=start_time)
    result = solve(request, load=load, max_samples=max_samples, budget=budget)
    plan, [solution] = result.trajectory, result.solutions
    arm = solution.arm
    if not solution.passed:
        failed = tuple(c for c in solution.checks if not c.passed)
        raise ChecksFailed(arm.name, tuple(c.name for c in failed), tuple(float(c.max_error) for c in failed))
    solver = same_solver(plan, solution)
    speed = result.speed[0] if result.speed else None
    timed: tuple[str, ...] = ()  # what the speed law says (the paper's: nothing, the output as before)
    if speed is not None:
        timed = (
            f"speed law {speed['name']}: cycle time {speed['duration']:.6g} s, solved and checked every "
            f"{speed['dt']:g} s",
        )
    if format == "rosbag":
        from loopkin.output.export.rosbag import DEFAULT_START_NS, write_rosbag

        start_ns = DEFAULT_START_NS if start_time is None else start_time
        written = write_rosbag(path, solution, start_ns=start_ns, overwrite=overwrite)
        n = len(solution.motion)
        return ExportResult(
            written,
            f"rosbag2 (MCAP) written to {written}/: 1 JointTrajectory ({n} points), 1 Path "
            f"({n} poses), {n} JointState; plan time 0 at {start_ns} ns",
            timed,
        )
    if format == "urscript":
        from loopkin.output.export.urscript import (
            GAIN,
            LOOKAHEAD_TIME,
            SERVO_PERIOD,
            ServoParameters,
            check_ur_conventions,
            write_urscript,
        )

        check_ur_conventions(arm.name, arm.model, arm.joint_names, arm.name)  # before the second solve
        servo = ServoParameters(
            lookahead_time=LOOKAHEAD_TIME if lookahead_time is None else lookahead_time,
            gain=GAIN if gain is None else gain,
        )
        resampled = resample(plan, solver, SERVO_PERIOD)
        written = write_urscript(path, resampled, ur=arm.name, servo=servo, overwrite=overwrite)
        unknown = [name for name, a in zip(arm.limits.names, arm.limits.acceleration, strict=True) if a == inf]
        notes = (
            (
                f"note: no acceleration limit is known for {', '.join(unknown)} (not checked; give one with "
                "--limits FILE)",
            )
            if unknown
            else ()
        )
        notes = (*notes, *timed)
        return ExportResult(
            written,
            f"URScript written to {written}: movej to the start, {len(resampled.motion) - 1} "
            f"servoj targets every {SERVO_PERIOD:g} s (lookahead_time {servo.lookahead_time:g} s, "
            f"gain {servo.gain:g})",
            notes,
        )
    from loopkin.output.export.rate_csv import rate_period, write_rate_csv

    assert rate is not None  # check_export: csv has a rate
    resampled = resample(plan, solver, rate_period(rate), joints=int(arm.model.nv), budget=budget)
    written = write_rate_csv(path, resampled, overwrite=overwrite)
    return ExportResult(written, f"{len(resampled.motion)} samples at {rate:g} Hz written to {written}", timed)


def export(
    request: SolveRequest,
    format: str,
    *,
    rate: float | None = None,
    start_time: int | None = None,
    lookahead_time: float | None = None,
    gain: float | None = None,
    load: ArmLoader = default_loader,
    max_samples: int | None = None,
    budget: Budget | None = None,
) -> ExportResult:
    """:func:`export_to` into a temporary folder, returned as bytes; nothing is left on disk.

    Parameters
    ----------
    request, format, rate, start_time, lookahead_time, gain, load, max_samples, budget
        As for :func:`export_to`.

    Returns
    -------
    ExportResult
        ``content``: the CSV and the URScript as the file ``loopkin export`` writes, byte for byte; the rosbag2
        folder as a zip archive of its files (``loopkin_bag/metadata.yaml``, ``loopkin_bag/loopkin_bag_0.mcap``);
        ``media_type``: ``text/csv``, ``text/plain`` or ``application/zip``; ``path``: the file's name.

    Raises
    ------
    InvalidInput, ChecksFailed
        As for :func:`export_to`.

    Examples
    --------
    >>> from loopkin import api
    >>> out = api.export(api.SolveRequest(arm="ur5"), "urscript")  # doctest: +SKIP
    >>> out.content.startswith(b"def loopkin_ur5")  # doctest: +SKIP
    True
    """
    name = {"rosbag": "loopkin_bag", "urscript": "loopkin.script", "csv": "loopkin.csv"}.get(format, "loopkin")
    with tempfile.TemporaryDirectory(prefix="loopkin-export-") as folder:
        path = Path(folder) / name
        result = export_to(
            path,
            request,
            format,
            rate=rate,
            start_time=start_time,
            lookahead_time=lookahead_time,
            gain=gain,
            load=load,
            max_samples=max_samples,
            budget=budget,
        )
        if path.is_dir():
            buffer = io.BytesIO()
            with zipfile.ZipFile(buffer, "w", compression=zipfile.ZIP_DEFLATED) as archive:
                for file in sorted(path.rglob("*")):
                    if file.is_file():
                        archive.write(file, f"{name}/{file.relative_to(path)}")
            content = buffer.getvalue()
        else:
            content = path.read_bytes()
    return ExportResult(Path(name), result.summary, result.notes, content, MEDIA_TYPES[format])
