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
