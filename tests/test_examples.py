"""The scripts and the notebook in examples/ run as written and print what their docstrings promise.

Each script runs as a user runs it (``python examples/NAME.py`` from the top of the checkout, the venv's
``loopkin`` on PATH) and its output is checked against numbers obtained independently in this suite: the paper's
§3 values (R = 0.008944 m, t_e = 0.81368 s; tests/test_paper.py) and the fitted speeds that tests/test_feasibility.py
checks against a bisection on ``solve``. The notebook is executed by nbclient on the venv's own python (ipykernel's
native ``python3`` kernel, which is ``sys.executable``: no kernel registration, no network).
"""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import pytest

from docs_runner import ROOT, environment

EXAMPLES = ROOT / "examples"
#: What each script must print (regular expressions, each on a line of its output).
EXPECTED = {
    "paper_corner.py": [
        r"loop radius R = 0\.008944 m, centre O1 = \[0\.5489, 0\.5479, 1\.0\] m",
        r"t_e = 0\.81368 s",
        r"peak tool speed 0\.250000 m/s",
        r"anthropomorphic: every check passed \(10 checks\).*fastest 0\.81894 m/s, bound by theta3 velocity",
        r"scara: every check passed \(10 checks\).*fastest 0\.77431 m/s, bound by theta1 effort",
        r"cartesian: every check passed \(10 checks\).*fastest 1\.00000 m/s, bound by lambda2 velocity",
    ],
    "own_urdf.py": [
        r"my_arm: 6 joints, tool frame 'tool', orientation fixed",
        r"fk_position .*: True",
        r"largest FK error along the path \d\.\d\de-1[0-9] m",  # within the fk_position tolerance 1e-10 m
        r"fastest feasible speed 0\.85\d+ m/s, bound by j2 effort",
    ],
    "polyline.py": [
        r"7 waypoints, length 0\.868768 m, duration 11\.3131 s",
        r"acceleration jumps: 0",  # clothoid transitions at every loop and blend, a stop in the middle
        r"22 pieces: leg1, c1\.MT1, c1\.clothoid1, c1\.arc, c1\.clothoid2, c1\.T2M",
        r"scara: every check passed \(10 checks\)",
    ],
    "service_client.py": [
        r"health: ok",
        r"plan: t_e = 0\.813681 s, R = 0\.008944 m",
        r"fit: scara v_max = 0\.7743149 m/s, bound by theta1 effort",
    ],
}


def test_every_script_is_tested() -> None:
    assert sorted(p.name for p in EXAMPLES.glob("*.py")) == sorted(EXPECTED)


@pytest.mark.parametrize("script", sorted(EXPECTED))
def test_example_script_prints_what_it_says(script: str) -> None:
    proc = subprocess.run(
        [sys.executable, str(EXAMPLES / script)],
        cwd=ROOT,
        env=environment(),
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert proc.returncode == 0, proc.stderr[-3000:]
    for pattern in EXPECTED[script]:
        assert re.search(pattern, proc.stdout), f"{script}: no line matches {pattern!r} in\n{proc.stdout}"


def test_the_notebook_runs_end_to_end(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """The paper's corner notebook executes without an error, draws its plots (PNG outputs), prints the paper's
    numbers, and embeds the replay page (an iframe whose srcdoc holds the meshcat scene)."""
    import nbformat
    from nbclient import NotebookClient

    for key, value in environment().items():
        monkeypatch.setenv(key, value)  # the kernel inherits them: this checkout's sources first
    notebook = nbformat.read(EXAMPLES / "paper_corner.ipynb", as_version=4)
    assert not any(cell.get("outputs") for cell in notebook.cells if cell.cell_type == "code"), "commit it cleared"
    client = NotebookClient(notebook, timeout=300, kernel_name="python3", resources={"metadata": {"path": tmp_path}})
    with pytest.MonkeyPatch.context() as patch:
        patch.chdir(tmp_path)
        client.execute()
    outputs = [out for cell in notebook.cells if cell.cell_type == "code" for out in cell.outputs]
    assert not [out for out in outputs if out.output_type == "error"]
    text = "".join(out.get("text", "") for out in outputs if out.output_type == "stream")
    assert "R = 0.008944 m" in text and "t_e = 0.81368 s" in text
    assert re.search(r"scara\s+0\.77431 m/s\s+theta1 effort", text), text
    assert "power_balance" in text and "FAIL" not in text
    images = [out for out in outputs if "image/png" in out.get("data", {})]
    assert len(images) == 2, "the tool's motion and the SCARA's joint accelerations"
    frames = [out["data"]["text/html"] for out in outputs if "text/html" in out.get("data", {})]
    assert len(frames) == 1 and frames[0].startswith("<iframe srcdoc=") and "meshcat" in frames[0]
