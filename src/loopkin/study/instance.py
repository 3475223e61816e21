"""A small instance of the tracking study, evaluated in this process (no Dask), for ``loopkin demo``."""

from __future__ import annotations

from pathlib import Path

from loopkin.study.figures import write_figures
from loopkin.study.sweep import evaluate_in_process, grid_points, write_table

#: The anthropomorphic arm at the paper's speed, loop radius 6, 9 (the paper's) and 18 mm, default and ×4 stiffness.
DEMO_GRID = (("anthropomorphic",), (0.006, 0.009, 0.018), (0.25,), (1.0, 4.0))


def write_small_instance(folder: Path) -> list[Path]:
    """Evaluate :data:`DEMO_GRID` and write its table, figures and summary into ``folder`` (created; files of the
    same names replaced). Returns the files written, the summary first."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    rows = evaluate_in_process(grid_points(*DEMO_GRID))
    write_table(folder, rows)
    files = write_figures(folder, rows)
    ordered = sorted(files, key=lambda p: (p.name != "summary.md", p.name))
    return [*ordered, folder / "table.csv", folder / "table.parquet"]
