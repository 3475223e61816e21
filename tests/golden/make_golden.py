"""Regenerate the golden 3-point outputs. Run ONLY with main's code from before issue 11 (commit 3530b4a):
the files are the reference that the path-based planner must reproduce byte for byte.

    git worktree add /tmp/old 3530b4a && cd /tmp/old && python tests/golden/make_golden.py
"""

import subprocess
import sys
from pathlib import Path

HERE = Path(__file__).parent
#: (name, plan options). The paper's example and corners in 3-D with Δ or R, sharp and obtuse, fast and slow.
CASES = [
    ("paper", []),
    (
        "corner1",
        [
            "--B=0.1,-0.2,0.3",
            "--M=0.5,0.4,0.9",
            "--E=-0.3,0.6,1.2",
            "--radius",
            "0.05",
            "--vmax",
            "0.8",
            "--dt",
            "0.012",
        ],
    ),
    (
        "corner2",
        [
            "--B=1.2,0.7,-0.4",
            "--M=0.9,0.75,-0.1",
            "--E=1.25,0.68,-0.35",
            "--delta",
            "0.07",
            "--vmax",
            "0.3",
            "--dt",
            "0.015",
        ],
    ),
    (
        "corner3",
        [
            "--B=-0.5,-0.5,0.2",
            "--M=0.5,-0.4,0.25",
            "--E=0.6,0.9,1.1",
            "--radius",
            "0.12",
            "--vmax",
            "1.7",
            "--dt",
            "0.006",
        ],
    ),
    (
        "corner4",
        [
            "--B=0.3,0.3,0.3",
            "--M=0.31,0.32,0.29",
            "--E=0.33,0.3,0.31",
            "--delta",
            "0.004",
            "--vmax",
            "0.05",
            "--dt",
            "0.006",
        ],
    ),
]

if __name__ == "__main__":
    for name, options in CASES:
        csv = HERE / f"{name}.csv"
        csv.unlink(missing_ok=True)
        out = subprocess.run(
            [sys.executable, "-m", "loopkin.cli", "plan", "--json", "--csv", str(csv), *options],
            check=True,
            capture_output=True,
            text=True,
        ).stdout
        (HERE / f"{name}.json").write_text(out)
