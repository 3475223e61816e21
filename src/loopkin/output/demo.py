"""``loopkin demo``: plan, solve the three arms, validate, and write every result into one folder."""

from __future__ import annotations

import functools
import html
import json
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

from loopkin.errors import InvalidInput, OutputExists
from loopkin.output.files import atomic_write, atomic_write_text
from loopkin.output.records import (
    CHECK_COLUMNS,
    PEAK_COLUMNS,
    check_rows,
    html_table,
    peak_rows,
    plan_record,
    solve_record,
    write_plan_csv,
    write_solve_csv,
)
from loopkin.paths.plan import Plan
from loopkin.pipeline import ArmSolution

if TYPE_CHECKING:
    from loopkin.feasibility.report import FeasibilityReport

#: The file that marks a folder as written by ``loopkin demo`` (so a rerun may overwrite it).
MARKER = ".loopkin-demo"


@dataclass(frozen=True)
class DemoOutput:
    """What :func:`write_demo` wrote: the folder and every file in it, in writing order."""

    folder: Path
    files: tuple[Path, ...]


def prepare_folder(folder: Path, *, force: bool) -> None:
    """Create ``folder``, or accept it if it is empty or was made by ``loopkin demo``; else refuse unless ``force``.

    With ``force`` files of the same names are replaced and nothing else in the folder is touched. The ownership
    marker is written by :func:`mark_folder` only once the whole demo has been written.
    """
    folder = Path(folder)
    if folder.exists() and not folder.is_dir():
        raise InvalidInput("out", f"{folder} is a file", "a folder path (new, empty, or made by loopkin demo)")
    if folder.is_dir() and any(folder.iterdir()) and not (folder / MARKER).exists() and not force:
        raise OutputExists(
            "out",
            str(folder),
            "it is not empty and loopkin did not make it; choose another folder or allow writing into it",
        )
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as error:
        raise InvalidInput("out", f"cannot create {folder} ({error.strerror})", "a writable folder path") from None


def mark_folder(folder: Path) -> Path:
    """Write the marker that lets a later ``loopkin demo`` rerun into ``folder``: only after a complete demo, so a
    failed run never claims a folder."""
    text = "written by loopkin demo; a rerun may overwrite the files in this folder\n"
    return atomic_write_text(Path(folder) / MARKER, text, parameter="out", overwrite=True)


def _plan_paragraph(plan: Plan) -> str:
    g = plan.geometry
    if g is not None:  # the paper's corner: passes through M at t_M1 and t_M2
        t_M1, t_M2 = plan.corners[0].passages
        return (
            f"B {g.B.tolist()}, M {g.M.tolist()}, E {g.E.tolist()} m; Δ = {g.delta:.4g} m, R = {g.R:.4g} m,\n"
            f"v_max = {plan.v_max:.4g} m/s; t_e = {plan.timing.t_e:.6g} s, passes through M at {t_M1:.6g} s and "
            f"{t_M2:.6g} s."
        )
    corners = "; ".join(f"{m.label} at " + ", ".join(f"{t:.4g}" for _, t in m.passages) + " s" for m in plan.marks)
    return (
        f"A polyline of {plan.length:.4g} m at v_max = {plan.v_max:.4g} m/s, "
        f"t_e = {plan.duration:.6g} s; corners: {corners}."
    )


#: What each Cartesian figure shows (index.html captions), by file stem.
FIGURE_CAPTIONS = {
    "fig04_path": "Fig. 4: the tool path in space, B → M → T1 → loop → T2 → M → E, with the loop centre O1.",
    "fig05_positions": "Fig. 5: tool position components over time (a) and the distance along the path (b).",
    "fig06_velocities": "Fig. 6: tool velocity components and speed |v|; |v| = v_max on the loop.",
    "fig07_accelerations": "Fig. 7: tool acceleration components and magnitude; it jumps at T1 and T2 "
    "(centripetal v_max²/R on the arc).",
    "tool_jerk": "Tool jerk (not in the paper): zero at B, M and E; infinite (a jump in acceleration) at T1, T2.",
}
#: What each joint figure shows, by quantity (the file stem is ``<arm>_<quantity>``).
JOINT_CAPTIONS = {
    "q": "joint positions along the path",
    "qd": "joint velocities, with the velocity limits (red dashed)",
    "qdd": "joint accelerations; they jump at T1 and T2 (dotted)",
    "tau": "joint torques/forces from RNEA, gravity included, with the effort limits (red dashed)",
}


def caption(stem: str) -> str:
    """The caption of figure ``stem`` in index.html: what it shows, with the paper's figure number."""
    if stem in FIGURE_CAPTIONS:
        return FIGURE_CAPTIONS[stem]
    arm, _, quantity = stem.rpartition("_")
    from loopkin.output.plots import PAPER_FIGURES

    number = PAPER_FIGURES.get(arm, {}).get(quantity)
    text = JOINT_CAPTIONS.get(quantity, quantity)
    return f"{arm}: {text}" + (f" (paper's Fig. {number})" if number else "") + "."


def _explained_check_rows(solutions: Sequence[ArmSolution]) -> list[tuple[str, ...]]:
    """:func:`check_rows` with each check's description (what it compares) as a last column."""
    descriptions = [c.description for s in solutions for c in s.checks]
    return [(*row, text) for row, text in zip(check_rows(solutions), descriptions, strict=True)]


#: Sub-folder of the tracking study's small instance (``loopkin study tracking``, :mod:`loopkin.study`).
STUDY_FOLDER = "study"


def _study_html(folder: Path, files: Sequence[Path]) -> str:
    """A section linking the tracking study's files (put at the end of the page's body; empty without them)."""
    if not files:
        return ""
    links = ", ".join(f'<a href="{f.relative_to(folder).as_posix()}">{f.name}</a>' for f in files)
    images = "\n".join(
        f'<p><img src="{f.relative_to(folder).as_posix()}" alt="{f.stem}"><br>Largest distance from the simulated tool '
        "to the planned path against the loop radius, at the paper's speed, default and 4× stiffer drives.</p>"
        for f in files
        if f.name.startswith("error_vs_radius")
    )
    return (
        "<section><h2>Tracking with elastic joints (a small instance of <code>loopkin study tracking</code>)</h2>\n"
        f"<p>The paper's loop on the anthropomorphic arm with elastic joints, three loop radii at 0.25 m/s: {links}."
        "</p>\n"
        f"{images}</section>\n"
    )


def _index_html(
    plan: Plan,
    solutions: Sequence[ArmSolution],
    figures: Sequence[Path],
    replay: str,
    failures: Sequence[str] = (),
    feasibility: str = "",
) -> str:
    images = "\n".join(
        f'<figure><img src="{f.name}" alt="{html.escape(caption(f.stem))}"><figcaption>{html.escape(caption(f.stem))}'
        "</figcaption></figure>"
        for f in figures
    )
    failed_html = ""
    if failures:
        items = "".join(f"<li>{html.escape(line)}</li>" for line in failures)
        failed_html = f"<h2>Arms that cannot follow this plan</h2>\n<ul>{items}</ul>\n"
    style = (
        "body{font-family:sans-serif;max-width:1100px;margin:auto;padding:1em}table{border-collapse:collapse;"
        "font-size:90%}td,th{border:1px solid #ccc;padding:2px 6px;text-align:right}"
        "img{max-width:100%}figure{margin:1em 0}"
        # No horizontal overflow (issue 23): wide tables scroll in their own box, text blocks wrap (at 80 % the
        # placement table's 125 columns fit the 1100 px column).
        "table{display:block;max-width:100%;overflow-x:auto}"
        "pre{font-size:80%;white-space:pre-wrap;overflow-wrap:anywhere}"
    )
    return f"""<!doctype html>
<html lang="en"><head><meta charset="utf-8"><title>loopkin demo</title><style>{style}</style></head>
<body>
<h1>loopkin demo: {plan.title} on three arms</h1>
<p>{_plan_paragraph(plan)}</p>
<p><a href="{replay}">Replay the motion of the three arms in 3-D</a> (self-contained, works offline).
Data: <a href="plan.json">plan.json</a>, <a href="solve.json">solve.json</a>, <a href="plan.csv">plan.csv</a>,
{", ".join(f'<a href="{s.arm.name}.csv">{s.arm.name}.csv</a>' for s in solutions)}.</p>
{failed_html}<h2>Checks</h2>
{html_table((*CHECK_COLUMNS, "what it checks"), _explained_check_rows(solutions))}
<h2>Peaks and limits</h2>
{html_table(PEAK_COLUMNS, peak_rows(solutions))}
{feasibility}
<h2>Figures</h2>
{images}
</body></html>
"""


def write_demo(
    folder: Path,
    plan: Plan,
    solutions: Sequence[ArmSolution],
    *,
    force: bool = False,
    failures: Sequence[str] = (),
    study: Callable[[Path], Sequence[Path]] | None = None,
    feasibility: FeasibilityReport | None = None,
) -> DemoOutput:
    """Write the plan and solve JSON, one CSV per arm, every figure, the replay HTML and ``index.html``.

    ``solutions``: the arms that could follow the plan (at least one); ``failures``: one line per arm that could
    not (listed in ``index.html``). The folder's marker is written last, after everything else succeeded.
    ``study``, if given, writes the tracking study's small instance into a folder (``study/``) and returns its
    files, summary first; ``index.html`` links them. ``feasibility``, if given, is drawn as the "how fast / which
    corner" section (:func:`loopkin.demo_run.feasibility_report` computes it)."""
    if not solutions:
        raise InvalidInput("solutions", "no arm could follow the plan", "at least one solved arm")
    from loopkin.output.plots import JOINT_QUANTITIES, fig_joints, plan_figures, save_figure
    from loopkin.output.replay import replay_arms, write_replay_html

    folder = Path(folder)
    prepare_folder(folder, force=force)
    ours = True  # the folder is new, empty, made by the demo, or forced: files of the demo's names are replaced
    written: list[Path] = []

    def text(name: str, content: str) -> None:
        written.append(atomic_write_text(folder / name, content, parameter="out", overwrite=ours))

    samples = solutions[0].samples
    text("plan.json", json.dumps(plan_record(plan), indent=2) + "\n")
    text("solve.json", json.dumps([solve_record(s) for s in solutions], indent=2) + "\n")
    written.append(
        atomic_write(folder / "plan.csv", lambda h: write_plan_csv(h, samples), parameter="out", overwrite=ours)
    )
    for s in solutions:
        write = functools.partial(write_solve_csv, solution=s)
        written.append(atomic_write(folder / f"{s.arm.name}.csv", write, parameter="out", overwrite=ours))
    figures: list[Path] = []
    for stem, fig in plan_figures(plan, samples).items():
        figures.append(save_figure(fig, folder / f"{stem}.png", overwrite=ours))
    for s in solutions:
        prismatic = [not r for r in s.arm.spec.revolute]
        values = {"q": s.motion.q, "qd": s.motion.qd, "qdd": s.motion.qdd, "tau": s.tau}
        bounds = {"qd": "velocity", "qdd": "acceleration", "tau": "effort"}  # limit lines on these
        for quantity in JOINT_QUANTITIES:
            limits = s.arm.limits.bounds(bounds[quantity]) if quantity in bounds else None
            fig = fig_joints(
                plan, s.arm.name, s.motion.t, values[quantity], s.arm.joint_names, prismatic, quantity, limits
            )
            figures.append(save_figure(fig, folder / f"{s.arm.name}_{quantity}.png", overwrite=ours))
    written.extend(figures)
    replay = write_replay_html(replay_arms(plan, solutions), samples.t, folder / "replay.html", overwrite=ours)
    written.append(Path(replay))
    study_files = list(study(folder / STUDY_FOLDER)) if study is not None else []  # issue-13: tracking study
    written.extend(study_files)
    # Issue 12's "how fast / which corner" section, drawn from the fits, placements and comparison given.
    from loopkin.output.feasibility_figures import feasibility_section

    section = ""
    if feasibility is not None:
        section, feasibility_files = feasibility_section(folder, feasibility, overwrite=ours)
        written.extend(feasibility_files)
    page = _index_html(plan, solutions, figures, "replay.html", failures, section)
    text("index.html", page.replace("</body></html>", _study_html(folder, study_files) + "</body></html>"))
    mark_folder(folder)
    return DemoOutput(folder=folder, files=tuple(written))
