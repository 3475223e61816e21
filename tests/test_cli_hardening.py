"""The CLI under attack, as a user meets it: real subprocesses, real signals, real file-system faults.

Exit status rule (README, "Exit codes"): 0 success · 1 a check failed or the motion is infeasible · 2 bad input or
usage (an output that cannot be written included) · 130 interrupted. Every failure is one line on stderr.
"""

from __future__ import annotations

import ast
import contextlib
import json
import os
import re
import signal
import stat
import subprocess
import time
import warnings
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest

from cli_run import run, spawn, start
from loopkin.cli import build_parser
from loopkin.errors import JointLimitExceeded
from loopkin.output import files
from loopkin.robots import ARM_NAMES, arm_spec

SRC = Path(__file__).resolve().parents[1] / "src" / "loopkin"
#: Enough samples that formatting the CSV takes seconds (406 914 rows), so that a signal lands in the middle.
BIG_DT = "2e-6"


def cli(*argv: str, timeout: float = 120, **kwargs: object) -> subprocess.CompletedProcess[str]:
    """``python -m loopkin.cli ARGV`` in a fresh process, warnings turned into errors (-W error)."""
    return spawn(*argv, warnings_as_errors=True, timeout=timeout, **kwargs)


def one_line(stderr: str) -> bool:
    return stderr.count("\n") == 1 and stderr.startswith("loopkin ") and "Traceback" not in stderr


def entries(folder: Path) -> list[str]:
    return sorted(p.name for p in folder.iterdir())


# ----------------------------------------------------------------------------------------------------- inputs


def test_negative_coordinates_need_no_equals_sign(tmp_path: Path) -> None:
    proc = cli("plan", "--json", "--B", "-0.1,0.2,1", "--M", "-1e-1,-.3,1", "--E", "0.2,-0.3,1", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    geometry = json.loads(proc.stdout)["geometry"]
    assert geometry["B"] == [-0.1, 0.2, 1.0] and geometry["M"] == [-0.1, -0.3, 1.0]
    args = build_parser().parse_args(["solve", "--base", "-0.1,-0.2,0.7,-1.5", "--vmax", "0.2"])
    assert args.base == (-0.1, -0.2, 0.7, -1.5)
    with pytest.raises(SystemExit):  # a real option after --B is still an option, not a value
        build_parser().parse_args(["plan", "--B", "--json"])


#: Bad inputs, each with the exit status it must give: 2 for bad input, 1 for an infeasible motion.
BATTERY: list[tuple[list[str], int]] = [
    (["plan", "--B", "1,2"], 2),
    (["plan", "--B", "1e400,0,0"], 2),
    (["plan", "--B", "nan,0,0"], 2),
    (["plan", "--M", "a,b,c"], 2),
    (["plan", "--E", "0.58,0.56,1"], 2),
    (["plan", "--vmax", "1e-300"], 2),
    (["plan", "--vmax", "1e300"], 2),
    (["plan", "--vmax", "-inf"], 2),
    (["plan", "--delta", "1e-300"], 0),  # a loop of 1e-300 m plans (no warning); solve refuses it (dt rule)
    (["plan", "--radius", "1e7"], 2),
    (["plan", "--dt", "1e-300"], 2),
    (["plan", "--dt", "-1"], 2),
    (["plan", "--B", "0,0,0", "--M", "1e-10,0,0", "--E", "1e-10,1e-10,0"], 2),
    (["plan", "--B", "1e6,1e6,1e6", "--M", "-1e6,-1e6,-1e6", "--E", "1e6,-1e6,1e6", "--dt", "10"], 0),
    (["solve", "--arm", "scara", "--base", "1e155,0,0"], 2),
    (["solve", "--arm", "scara", "--base", "0,0,0,1e300"], 2),
    (["solve", "--arm", "scara", "--base", "inf,0,0"], 2),
    (["solve", "--arm", "scara", "--base", "0,0,0"], 1),
    (["solve", "--arm", "anthropomorphic", "--B", "1,1,1"], 1),
    (["solve", "--arm", "cartesian", "--vmax", "1e6"], 2),
    (["solve", "--arm", "scara", "--vmax", "5", "--dt", "0.0005"], 1),
    (["solve", "--arm", "scara", "--branch", "x\ny"], 2),
    (["replay", "--slowdown", "-1", "--html", "x.html"], 2),
    (["replay", "--slowdown", "1e300", "--html", "x.html"], 2),
    (["demo", "--dt", "1"], 2),
]


def test_bad_input_battery_is_one_line_each_with_warnings_as_errors(tmp_path: Path, capsys, monkeypatch) -> None:
    """No numpy or Python warning reaches stderr on any of these inputs: turned into errors here, any warning would
    escape as an exception (a traceback) and fail the test."""
    monkeypatch.chdir(tmp_path)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with np.errstate(all="warn"):
            for argv, status in BATTERY:
                code, _, err = run(capsys, *argv)  # argparse's own errors included
                assert code == status, (argv, code, err)
                assert (code == 0 and err == "") or one_line(err), (argv, err)


def test_base_out_of_range_in_a_real_process() -> None:
    proc = cli("solve", "--arm", "scara", "--base", "1e155,0,0")
    assert proc.returncode == 2 and one_line(proc.stderr) and "--base" in proc.stderr, proc.stderr
    assert "out of range" in proc.stderr and "Warning" not in proc.stderr


def test_control_characters_are_escaped(tmp_path: Path) -> None:
    proc = cli("plan", "--csv", str(tmp_path / "no\nsuch\x1b[31m" / "x.csv"))
    assert proc.returncode == 2 and one_line(proc.stderr), proc.stderr
    assert "no\\nsuch\\x1b[31m" in proc.stderr
    proc = cli("plan", "--B", "1\n2")
    assert proc.returncode == 2 and one_line(proc.stderr) and "1\\n2" in proc.stderr, proc.stderr


# ------------------------------------------------------------------------------------------------------ files


@contextlib.contextmanager
def tmpfs(where: Path, options: str) -> Iterator[Path]:
    """A tmpfs mounted at ``where`` (needs root and the right to mount; else the test is skipped)."""
    where.mkdir()
    if os.geteuid() != 0:
        pytest.skip("mounting a tmpfs needs root")
    done = subprocess.run(["mount", "-t", "tmpfs", "-o", options, "tmpfs", str(where)], capture_output=True)
    if done.returncode != 0:
        pytest.skip(f"cannot mount a tmpfs here: {done.stderr.decode().strip()}")
    try:
        yield where
    finally:
        subprocess.run(["umount", "-l", str(where)], check=False)


def test_full_disk_is_one_line_and_leaves_nothing(tmp_path: Path) -> None:
    with tmpfs(tmp_path / "small", "size=64k") as small:
        target = small / "plan.csv"
        proc = cli("plan", "--csv", str(target), "--dt", "1e-4")  # ~2 MB of CSV into 64 KiB
        assert proc.returncode == 2 and one_line(proc.stderr), proc.stderr
        assert str(target) in proc.stderr and "No space left on device" in proc.stderr
        assert entries(small) == []  # no half-written target, no temporary file


def test_read_only_folder_is_one_line(tmp_path: Path) -> None:
    if os.geteuid() == 0:
        cm: contextlib.AbstractContextManager[Path] = tmpfs(tmp_path / "ro", "ro,size=64k")
    else:
        folder = tmp_path / "ro"
        folder.mkdir()
        folder.chmod(0o555)
        cm = contextlib.nullcontext(folder)
    with cm as folder:
        proc = cli("plan", "--csv", str(folder / "plan.csv"), "--dt", "0.01")
        assert proc.returncode == 2 and one_line(proc.stderr), proc.stderr
        assert "Read-only file system" in proc.stderr or "Permission denied" in proc.stderr
        assert entries(folder) == []


def test_file_size_limit_is_one_line(tmp_path: Path) -> None:
    target = tmp_path / "plan.csv"
    proc = spawn("plan", "--csv", str(target), "--dt", "1e-4", prefix=["prlimit", "--fsize=65536"])
    assert proc.returncode == 2 and one_line(proc.stderr), proc.stderr
    assert "File too large" in proc.stderr and entries(tmp_path) == []


@pytest.mark.parametrize("argv", [["plan", "--json"], ["plan"]])
def test_full_standard_output_is_one_line(argv: list[str]) -> None:
    with open("/dev/full", "w") as full:
        proc = spawn(*argv, stdout=full)
    assert proc.returncode == 2 and one_line(proc.stderr), proc.stderr
    assert "standard output" in proc.stderr and "No space left on device" in proc.stderr


def test_special_files_are_never_replaced(tmp_path: Path) -> None:
    proc = cli("plan", "--csv", "/dev/full", "--force", "--dt", "0.01")
    assert proc.returncode == 2 and one_line(proc.stderr) and "character device" in proc.stderr, proc.stderr
    assert stat.S_ISCHR(os.stat("/dev/full").st_mode)
    fifo = tmp_path / "pipe"
    os.mkfifo(fifo)
    proc = cli("plan", "--csv", str(fifo), "--force", "--dt", "0.01")
    assert proc.returncode == 2 and "FIFO" in proc.stderr and stat.S_ISFIFO(os.stat(fifo).st_mode), proc.stderr
    proc = cli("plan", "--csv", "-", "--dt", "0.01")  # '-' is standard output
    assert proc.returncode == 0 and proc.stderr == ""
    rows = proc.stdout.splitlines()
    assert rows[0].startswith("t,segment,x,y,z") and len(rows) == 1 + 83  # 0.8137 s at 0.01 s: 83 samples


def test_umask_is_honoured_and_a_replaced_file_keeps_its_mode(tmp_path: Path) -> None:
    new = tmp_path / "new.csv"
    assert cli("plan", "--csv", str(new), "--dt", "0.01", umask=0o077).returncode == 0
    assert stat.S_IMODE(new.stat().st_mode) == 0o600
    shared = tmp_path / "shared.csv"
    assert cli("plan", "--csv", str(shared), "--dt", "0.01", umask=0o022).returncode == 0
    assert stat.S_IMODE(shared.stat().st_mode) == 0o644
    private = tmp_path / "private.csv"
    private.write_text("mine\n")
    private.chmod(0o600)
    assert cli("plan", "--csv", str(private), "--dt", "0.01", "--force", umask=0o022).returncode == 0
    assert stat.S_IMODE(private.stat().st_mode) == 0o600 and private.read_text().startswith("t,segment")


def test_demo_marks_its_folder_only_after_success(tmp_path: Path) -> None:
    out = tmp_path / "demo"
    (out / "plan.json").mkdir(parents=True)  # in the way of the demo's first file
    proc = cli("demo", "--out", str(out), "--force", "--dt", "0.005", timeout=300)
    assert proc.returncode == 2 and one_line(proc.stderr) and "plan.json" in proc.stderr, proc.stderr
    assert not (out / ".loopkin-demo").exists()


def test_demo_takes_the_plan_options(tmp_path: Path) -> None:
    out = tmp_path / "demo"
    proc = cli("demo", "--out", str(out), "--vmax", "0.2", "--dt", "0.004", timeout=300)
    assert proc.returncode == 0, proc.stderr
    plan = json.loads((out / "plan.json").read_text())
    # v_max 0.2 instead of the paper's 0.25: the constant-speed piece M→T1 takes Δs / v_max.
    assert plan["timing"]["t_MT1"] == pytest.approx(plan["lengths"]["MT1"] / 0.2, rel=1e-12)
    assert (out / ".loopkin-demo").exists()
    rows = (out / "scara.csv").read_text().splitlines()
    assert float(rows[2].split(",")[0]) == pytest.approx(0.004, rel=1e-12)


# ---------------------------------------------------------------------------------------------------- signals


def start_big_write(folder: Path) -> tuple[subprocess.Popen[str], Path]:
    """Start ``plan --csv`` of ~400 000 rows and return once its temporary file holds some rows."""
    proc = start(
        "plan", "--csv", str(folder / "big.csv"), "--dt", BIG_DT, stdout=subprocess.PIPE, stderr=subprocess.PIPE
    )
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline:
        temps = [p for p in folder.iterdir() if p.name.endswith(files.TMP_SUFFIX)]
        if temps and temps[0].stat().st_size > 100_000:  # formatting is under way
            return proc, temps[0]
        if proc.poll() is not None:
            break
        time.sleep(0.01)
    proc.kill()
    raise AssertionError(f"the write never started: {proc.communicate()}")


@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM])
def test_interrupt_while_formatting_the_csv_stops_at_once(tmp_path: Path, signum: int) -> None:
    proc, _ = start_big_write(tmp_path)
    sent = time.monotonic()
    proc.send_signal(signum)
    _, err = proc.communicate(timeout=30)
    took = time.monotonic() - sent
    assert proc.returncode == 130 and one_line(err) and "interrupted" in err, err
    assert took <= 0.5, f"{took:.3f} s"  # the bound: a CSV chunk takes ~35 ms here
    assert entries(tmp_path) == []  # no target, no temporary file


def test_temporary_file_of_a_killed_process_is_removed_by_the_next_run(tmp_path: Path) -> None:
    proc, temp = start_big_write(tmp_path)
    proc.kill()  # SIGKILL: no handler runs, the temporary file stays
    proc.communicate(timeout=30)
    assert temp.exists() and not (tmp_path / "big.csv").exists()
    old = time.time() - 60  # as if the kill had happened a minute ago (files.STALE_AFTER = 5 s)
    os.utime(temp, (old, old))
    live = tmp_path / f".other.csv.{os.getpid()}.0123abcd{files.TMP_SUFFIX}"  # a live writer's: kept
    live.write_text("being written")
    os.utime(live, (old, old))
    assert cli("plan", "--csv", str(tmp_path / "small.csv"), "--dt", "0.01").returncode == 0
    assert entries(tmp_path) == sorted([live.name, "small.csv"])


# -------------------------------------------------------------------------------------- exit codes and messages


def test_exit_codes(tmp_path: Path) -> None:
    assert cli("plan", "--dt", "0.01").returncode == 0
    assert cli("plan", "--vmax", "0").returncode == 2
    limit = cli("solve", "--arm", "scara", "--vmax", "5", "--dt", "0.0005")
    assert limit.returncode == 1 and one_line(limit.stderr) and "exceeds its limit" in limit.stderr
    assert "(options: --vmax" in limit.stderr  # the CLI names its options beside the library's hint
    unreachable = cli("solve", "--arm", "scara", "--base", "0,0,0")
    assert unreachable.returncode == 1 and "outside its workspace" in unreachable.stderr


def test_limit_hints_fit_the_quantity() -> None:
    def hint(quantity: str) -> str:
        error = JointLimitExceeded(arm="a", joint="j", quantity=quantity, sample=0, t=0.0, value=2.0, limit=1.0)
        return str(error).split("; ", 1)[1]

    assert "vmax" not in hint("position").replace("slower loop", "") and "move the path" in hint("position")
    assert "lower vmax" in hint("velocity") and "lower vmax" in hint("effort") and "gravity" in hint("effort")
    assert "delta or radius" in hint("acceleration")


def test_library_messages_never_name_cli_flags() -> None:
    """No error message outside loopkin.cli holds an ``--option`` word: the HTTP service reuses the library's
    messages, and the CLI adds its own option names. Messages are every string in errors.py, inside a ``raise``, or
    bound to a name with HINT in it (CLI text tables, such as place's ``--base`` column, are not messages)."""
    flag = re.compile(r"(?<![\w-])--[a-z]")
    offenders = []
    for path in SRC.rglob("*.py"):
        if "cli" in path.relative_to(SRC).parts:
            continue
        tree = ast.parse(path.read_text(encoding="utf-8"))
        roots: list[ast.AST] = [tree] if path.name == "errors.py" else []
        for node in ast.walk(tree):
            if isinstance(node, ast.Raise):
                roots.append(node)
            elif isinstance(node, ast.Assign) and any(isinstance(t, ast.Name) and "HINT" in t.id for t in node.targets):
                roots.append(node.value)
        docstrings = {
            id(node.body[0].value)
            for node in ast.walk(tree)
            if isinstance(node, (ast.Module, ast.ClassDef, ast.FunctionDef, ast.AsyncFunctionDef))
            and node.body
            and isinstance(node.body[0], ast.Expr)
        }
        for root in roots:
            for leaf in ast.walk(root):
                text = leaf.value if isinstance(leaf, ast.Constant) and isinstance(leaf.value, str) else ""
                if id(leaf) not in docstrings and flag.search(text):
                    offenders.append(f"{path.relative_to(SRC)}:{leaf.lineno}: {text!r}")
    assert offenders == []


def test_solve_all_reports_every_arm() -> None:
    """At v_max = 1 m/s two arms exceed a velocity limit and the Cartesian one does not: all three are reported."""
    proc = cli("solve", "--vmax", "1", "--dt", "0.0005")
    assert proc.returncode == 1
    lines = proc.stderr.splitlines()
    assert len(lines) == 2 and all(line.startswith("loopkin solve: error: path: ") for line in lines), lines
    assert "anthropomorphic" in lines[0] and "scara" in lines[1]
    assert "cartesian" in proc.stdout and "fk_position" in proc.stdout
    docs = json.loads(cli("solve", "--vmax", "1", "--dt", "0.0005", "--json").stdout)
    assert [d["arm"] for d in docs] == list(ARM_NAMES)
    assert [d["passed"] for d in docs] == [False, False, True]
    assert docs[0]["error"]["kind"] == "JointLimitExceeded" and docs[0]["error"]["quantity"] == "velocity"


def test_version_and_help() -> None:
    from loopkin import __version__

    version = cli("--version")
    assert version.returncode == 0 and version.stdout.strip() == f"loopkin {__version__}"
    for command in ("plan", "solve", "replay", "demo"):
        text = cli(command, "--help").stdout
        assert "``" not in text and "(default: 0.25)" in text and "(default: 0.001)" in text, command
    solve = cli("solve", "--help").stdout
    for name in ARM_NAMES:
        for branch in arm_spec(name).branches:
            assert branch in solve, branch
    replay = cli("replay", "--help").stdout
    # the old spelling --speed is not offered (--speed-law, the speed law's option, is another option)
    assert "--slowdown" in replay and re.search(r"--speed(?![-\w])", replay) is None
    top = cli("--help").stdout
    assert "``" not in top and "130" in top


def test_help_never_shows_a_python_value_as_a_default() -> None:
    """Every command's --help: no "(default: [])" (what the repeatable options showed) nor any other Python list or
    tuple; the repeatable options say what giving none means (in-process, the same parser as the command line)."""
    import argparse

    from loopkin.cli.common import Parser

    parser = build_parser()
    (commands,) = [a for a in parser._actions if isinstance(a, argparse._SubParsersAction)]
    seen = 0
    for name, command in commands.choices.items():
        text = " ".join(command.format_help().split())  # argparse wraps to the terminal's width
        assert not re.search(r"default: *[\[(]", text), (name, re.findall(r"\(default: *[\[(][^)]*\)", text))
        seen += "--lock JOINT=VALUE" in text
    assert seen >= 5, "the commands that take an arm (solve, replay, fit, place, compare, export) were looked at"
    solve = " ".join(commands.choices["solve"].format_help().split())
    assert "remove a joint, fixed at VALUE [rad or m] (repeatable) (default: none)" in solve
    assert "besides the URDF's own (repeatable) (default: none)" in solve
    assert "default: the arm's own list at its home values" in solve and "hold_order" in solve
    # the rule itself, on an option of each kind
    probe = Parser(prog="probe")
    probe.add_argument("--none", action="append", default=[], help="a repeatable option")
    probe.add_argument("--some", action="append", default=["a", "b"], help="one preset")
    probe.add_argument("--point", default=(0.5, 0.25), help="a point")
    text = " ".join(probe.format_help().split())
    assert "a repeatable option (default: none)" in text and "one preset (default: a, b)" in text
    assert "a point (default: 0.5,0.25)" in text


def test_python_dash_m_loopkin_is_the_loopkin_command(tmp_path: Path) -> None:
    """``python -m loopkin`` runs the same CLI as ``loopkin`` (and ``python -m loopkin.cli``): same output."""
    short = spawn("plan", "--json", module="loopkin", warnings_as_errors=True, cwd=tmp_path)
    assert short.returncode == 0, short.stderr
    assert short.stdout == cli("plan", "--json", cwd=tmp_path).stdout
