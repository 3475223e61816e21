"""A sweep's folder: what it holds, how it is read back, and what a new or resumed sweep may do with it.

The folder holds ``study.json`` (the settings and the grid), ``table.parquet`` and ``table.csv`` (one row per
finished point). Reading them never ends in a traceback: a file that cannot be read is an
:class:`~loopkin.errors.InvalidInput` naming it and how to start over. A resumed sweep keeps every finished row:
a grid that would leave some out is refused, naming the values that differ (a grid that only adds points is merged).

:func:`write_table` writes the table (each file atomically), :func:`prepare_folder` makes the folder of a new
sweep or checks a resumed one.

Before a sweep starts, :func:`check_budget` estimates its memory (:mod:`loopkin.budget`: grid points, RK4 steps of
the longest simulation, worker processes) and refuses one that would not fit.
"""

from __future__ import annotations

import csv
import json
import os
from collections.abc import Sequence
from pathlib import Path
from typing import IO, Any

from loopkin.budget import Budget, current
from loopkin.errors import InvalidInput, LoopkinError, OutputExists
from loopkin.output.files import atomic_write, atomic_write_text
from loopkin.study.evaluate import COLUMNS, StudyPoint, StudySettings

#: The files of a sweep folder.
SETTINGS_FILE = "study.json"
PARQUET_FILE = "table.parquet"
CSV_FILE = "table.csv"
#: The point columns, in the order a differing grid is described.
_GRID = (("arm", "arm"), ("radius", "radius"), ("vmax", "vmax"), ("stiffness", "stiffness"))


#: The options a corrupt folder's message points at.
START_OVER = ("out", "resume")


def _start_over(folder: Path) -> str:
    return f"a readable sweep; to start over, remove {folder} or sweep into another out folder without resume"


def read_settings(folder: Path) -> dict[str, Any]:
    """The record of ``folder/study.json``; :class:`InvalidInput` naming the file when it is not a sweep's."""
    path = Path(folder) / SETTINGS_FILE
    try:
        record = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, ValueError) as error:
        reason = getattr(error, "strerror", None) or str(error).splitlines()[0]
        raise InvalidInput(
            "resume", f"{path} cannot be read ({reason})", _start_over(Path(folder)), related=START_OVER
        ) from None
    if not isinstance(record, dict) or not isinstance(record.get("settings"), dict):
        raise InvalidInput(
            "resume",
            f"{path} is not a sweep's settings (no 'settings' object)",
            _start_over(Path(folder)),
            related=START_OVER,
        )
    return record


def read_table(folder: Path) -> list[dict[str, Any]]:
    """The rows of ``folder/table.parquet`` (empty if there is none); :class:`InvalidInput` naming the file when it
    cannot be read (truncated, not Parquet, other columns)."""
    import pyarrow.parquet as pq

    from loopkin.study.evaluate import COLUMNS

    path = Path(folder) / PARQUET_FILE
    if not path.is_file():
        return []
    try:
        rows: list[dict[str, Any]] = pq.read_table(path).to_pylist()
    except (OSError, ValueError) as error:  # pyarrow's ArrowInvalid is a ValueError, ArrowIOError an OSError
        reason = str(error).splitlines()[0] if str(error) else type(error).__name__
        raise InvalidInput(
            "resume", f"{path} cannot be read ({reason})", _start_over(Path(folder)), related=START_OVER
        ) from None
    missing = [c for c in COLUMNS if rows and c not in rows[0]]
    if missing:
        raise InvalidInput(
            "resume", f"{path} lacks the columns {', '.join(missing)}", _start_over(Path(folder)), related=START_OVER
        )
    return rows


def check_folder(folder: Path, settings: StudySettings, *, resume: bool) -> None:
    """Raise if ``folder`` cannot take a new sweep (or, with ``resume``, is not a sweep with the same settings);
    writes nothing."""
    folder = Path(folder)
    marker = folder / SETTINGS_FILE
    if folder.exists() and not folder.is_dir():
        raise InvalidInput("out", f"{folder} is a file", "a folder path")
    if resume:
        if not marker.is_file():
            raise InvalidInput("resume", f"{folder} holds no sweep ({SETTINGS_FILE} missing)", "a folder of a sweep")
        previous = read_settings(folder)
        if previous.get("settings") != settings.record():
            raise InvalidInput(
                "resume",
                f"{folder} was swept with settings {previous.get('settings')}",
                f"the same settings ({settings.record()}) or another folder",
            )
    elif folder.is_dir() and any(folder.iterdir()):
        raise OutputExists(
            "out", str(folder), "it is not empty; resume that sweep or choose another folder", related=("resume",)
        )


def _values(values: Any) -> str:
    shown = sorted(values, key=str)
    text = ", ".join(v if isinstance(v, str) else f"{v:g}" for v in shown[:6])
    return text + (f", … ({len(shown)} in all)" if len(shown) > 6 else "")


def check_kept(folder: Path, rows: Sequence[dict[str, Any]], points: Sequence[StudyPoint]) -> None:
    """Refuse a resumed grid ``points`` that leaves out finished ``rows`` of ``folder`` (they would be dropped from
    the table), naming the values of the finished rows that the new grid lacks."""
    wanted = {p.key for p in points}
    dropped = [row for row in rows if _point(row).key not in wanted]
    if not dropped:
        return
    differences = []
    for column, option in _GRID:
        asked = {getattr(p, column) for p in points}
        lacking = {row[column] for row in dropped} - asked
        if lacking:
            differences.append(f"{option} {_values(lacking)}")
    what = "; ".join(differences) or "other combinations of the same values"
    raise InvalidInput(
        "resume",
        f"{folder} holds {len(dropped)} finished row(s) outside this grid ({what})",
        "the sweep's grid, or one that contains it (rows are added, never dropped), or another out folder",
        related=("radius", "vmax", "arm", "out"),
    )


def _point(row: dict[str, Any]) -> StudyPoint:
    return StudyPoint(row["arm"], float(row["radius"]), float(row["vmax"]), float(row["stiffness"]))


def longest_duration(settings: StudySettings, radii: Sequence[float], speeds: Sequence[float]) -> float:
    """The longest loop time t_e [s] of the grid (planned at the smallest speed, for the smallest and the largest
    radius; 0 when none can be planned: those points become error rows)."""
    from loopkin.trajectory import plan_loop

    longest = 0.0
    if not radii or not speeds:
        return longest
    for radius in {min(radii), max(radii)}:
        try:
            plan = plan_loop(settings.B, settings.M, settings.E, vmax=min(speeds), radius=radius)
        except LoopkinError:
            continue
        longest = max(longest, float(plan.timing.t_e))
    return longest


def check_budget(
    arms: Sequence[str],
    radii: Sequence[float],
    speeds: Sequence[float],
    stiffnesses: int,
    settings: StudySettings,
    *,
    workers: int | None,
    scheduler: str | None,
    budget: Budget | None = None,
) -> float:
    """Refuse a sweep over ``arms`` × ``radii`` × ``speeds`` × ``stiffnesses`` (a count) that would not fit the
    memory ``budget`` (:meth:`loopkin.budget.Budget.check_study`; ``workers`` local processes, default one per
    core, none counted with a ``scheduler``); returns the estimate [bytes]. Checked before the grid is made."""
    from loopkin.arms.registry import arm_spec

    points = len(arms) * len(radii) * len(speeds) * stiffnesses
    local = 0 if scheduler is not None else (workers if workers is not None else len(os.sched_getaffinity(0)))
    joints = max((len(arm_spec(a).joint_names) for a in arms), default=3)
    duration = longest_duration(settings, radii, speeds)
    from loopkin.study.simulate import H_MAX

    return current(budget).check_study(points, duration, settings.h_max, joints, local, largest_step=H_MAX)


_TEXT = {"arm", "status", "torque_joint"}
_INT = {"steps"}


def _schema() -> Any:
    import pyarrow as pa

    fields = [(c, pa.string() if c in _TEXT else pa.int64() if c in _INT else pa.float64()) for c in COLUMNS]
    return pa.schema(fields)


def _csv_value(value: Any) -> str:
    if isinstance(value, float):
        return repr(value)  # round-trips exactly; inf / nan as Python spells them
    return str(value)


def write_table(folder: Path, rows: Sequence[dict[str, Any]]) -> None:
    """Write ``rows`` to ``table.parquet`` and ``table.csv`` in ``folder``, each atomically (replacing them)."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    table = pa.Table.from_pylist([{c: row[c] for c in COLUMNS} for row in rows], schema=_schema())

    def parquet(handle: IO[Any]) -> None:
        pq.write_table(table, handle)

    def text(handle: IO[Any]) -> None:
        writer = csv.writer(handle, lineterminator="\n")
        writer.writerow(COLUMNS)
        for row in rows:
            writer.writerow([_csv_value(row[c]) for c in COLUMNS])

    atomic_write(folder / PARQUET_FILE, parquet, parameter="out", overwrite=True, binary=True)
    atomic_write(folder / CSV_FILE, text, parameter="out", overwrite=True)


def _settings_record(settings: StudySettings, points: Sequence[StudyPoint]) -> dict[str, Any]:
    return {"written_by": "loopkin study tracking", "settings": settings.record(), "points": len(points)}


def prepare_folder(folder: Path, settings: StudySettings, points: Sequence[StudyPoint], *, resume: bool) -> None:
    """Create ``folder`` for a new sweep, or check that a resumed one was made with the same settings."""
    folder = Path(folder)
    check_folder(folder, settings, resume=resume)
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as error:
        raise InvalidInput("out", f"cannot create {folder} ({error.strerror})", "a writable folder path") from None
    text = json.dumps(_settings_record(settings, points), indent=2) + "\n"
    atomic_write_text(folder / SETTINGS_FILE, text, parameter="out", overwrite=True)
