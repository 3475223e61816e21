"""The README's Quick start runs as written: every `loopkin …` command exits 0, every Python block executes."""

import re
import shlex
import subprocess
import sys
from pathlib import Path

import pytest

README = Path(__file__).resolve().parents[1] / "README.md"
SECTION = README.read_text(encoding="utf-8").split("## Quick start", 1)[1].split("\n## ", 1)[0]
COMMANDS = [
    line.split("  #")[0].strip()
    for block in re.findall(r"```sh\n(.*?)```", SECTION, flags=re.S)
    for line in block.splitlines()
    if line.startswith("loopkin ")
]
PYTHON = re.findall(r"```python\n(.*?)```", SECTION, flags=re.S)


def test_the_quick_start_has_commands_and_code():
    assert len(COMMANDS) >= 8 and PYTHON


@pytest.mark.parametrize("command", COMMANDS)
def test_quick_start_command_runs(command, tmp_path):
    argv = shlex.split(command)
    proc = subprocess.run([sys.executable, "-m", "loopkin.cli", *argv[1:]], cwd=tmp_path, capture_output=True,
                          text=True, timeout=300)  # fmt: skip
    assert proc.returncode == 0, proc.stderr


@pytest.mark.parametrize("code", PYTHON)
def test_quick_start_python_runs(code):
    exec(compile(code, str(README), "exec"), {})


def test_readme_cites_the_paper_correctly():
    text = README.read_text(encoding="utf-8")
    assert "Marek Boryga" in text and "Kołodziej" not in text
    assert "60 (2014) 12, 804–814" in text and "10.5545/sv-jme.2014.1965" in text


def test_readme_exit_code_table_is_the_cli_rule():
    from loopkin.cli import common

    text = README.read_text(encoding="utf-8")
    table = text[text.index("### Exit codes") :].split("\n\n")[1]
    statuses = [int(line.split("|")[1]) for line in table.splitlines()[2:]]
    assert statuses == [common.EXIT_OK, common.EXIT_FAILED, common.EXIT_USAGE, common.EXIT_INTERRUPTED]
    assert "limit" in table.splitlines()[3] and "bad input" in table.splitlines()[4]


def test_packaging_truths():
    """The license pyproject declares is the LICENSE file; CI runs the linters before the tests."""
    import tomllib

    root = README.parent
    assert tomllib.loads((root / "pyproject.toml").read_text())["project"]["license"] == "BSD-3-Clause"
    assert (root / "LICENSE").read_text().startswith("BSD 3-Clause License")
    steps = [line.strip() for line in (root / ".ci" / "run").read_text().splitlines() if line.startswith("make")]
    assert steps == ["make lint", "make test"]
