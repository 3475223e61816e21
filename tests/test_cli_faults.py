"""Faults at the CLI's edges (issue 25): a sweep's folder resumed with another grid, complete, or corrupt; a
rosbag or a compare that cannot be written (file-size limit, a folder the OS refuses, SIGKILL); compare on input
the planner refuses; limits files that are FIFOs or for another arm; broken URDFs; clothoids that overflow. Every
one ends in one line on stderr (exit 2), and nothing a user made is dropped."""

from __future__ import annotations

import os
import resource
import shutil
import signal
import subprocess
import time
from collections.abc import Iterator
from pathlib import Path

import pytest

import urdf_maker
from cli_run import run as cli
from cli_run import run_redirected, spawn, start
from loopkin.errors import InvalidInput
from loopkin.output.files import TMP_SUFFIX, OutputSet


def _run(*argv: str, fsize: int | None = None, timeout: float = 120) -> subprocess.CompletedProcess[str]:
    """The CLI in a subprocess (C++ stderr and file-size limits are per process), ``fsize`` bytes at most per
    file when given."""

    def limit() -> None:
        if fsize is not None:
            resource.setrlimit(resource.RLIMIT_FSIZE, (fsize, fsize))

    return spawn(*argv, preexec_fn=limit, timeout=timeout)


def _one_line(err: str) -> str:
    assert err.count("\n") == 1 and "Traceback" not in err, err
    return err.strip()


def _leftovers(folder: Path) -> list[str]:
    return sorted(p.name for p in folder.iterdir() if p.name.startswith("."))


# --- study: resume keeps every finished row ----------------------------------------------------------------------

ARGS = [
    "study",
    "tracking",
    "--arm",
    "anthropomorphic",
    "--radius",
    "0.006:0.012:2",
    "--vmax",
    "0.8:1.0:2",
    "--stiffness",
    "1",
    "--quiet",
    "--workers",
    "1",
]


@pytest.fixture(scope="module")
def finished(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A complete 4-point sweep, run for real on a LocalCluster of one worker."""
    pytest.importorskip("distributed")
    out = tmp_path_factory.mktemp("study") / "sweep"
    code, _, err = run_redirected(*ARGS, "--out", str(out))
    assert code == 0, err
    return out


@pytest.fixture
def sweep(finished: Path, tmp_path: Path) -> Iterator[Path]:
    copy = tmp_path / "sweep"
    shutil.copytree(finished, copy)
    yield copy


def _rows(folder: Path) -> list[str]:
    return (folder / "table.csv").read_text().splitlines()


def test_resuming_a_complete_sweep_prints_its_result(sweep: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """Was `ValueError: No clients found` from as_completed(); now the summary, nothing evaluated, table as it was."""
    before = _rows(sweep)
    code, out, err = cli(capsys, *ARGS, "--out", str(sweep), "--resume")
    assert code == 0, err
    assert "0 evaluated, 4 already done" in out and "Traceback" not in err, (out, err)
    assert _rows(sweep) == before and len(before) == 5


def test_resuming_with_a_grid_that_drops_rows_is_refused(sweep: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """Was exit 0 and a table cut down to the new grid; now refused, naming the radius the grid lacks, table kept
    byte for byte, and no banner before the error."""
    before = (sweep / "table.parquet").read_bytes(), _rows(sweep)
    argv = [a if a != "0.006:0.012:2" else "0.006" for a in ARGS]
    code, _, err = cli(capsys, *argv, "--out", str(sweep), "--resume")
    line = _one_line(err)
    assert code == 2 and "--resume:" in line and "2 finished row(s) outside this grid (radius 0.012)" in line, line
    assert "simulations on" not in err
    assert ((sweep / "table.parquet").read_bytes(), _rows(sweep)) == before


def test_a_grid_that_contains_the_sweep_is_merged(sweep: Path) -> None:
    """check_kept passes a superset (the finished rows are kept, the new points evaluated) and names a subset."""
    from loopkin.study.folder import check_kept, read_table
    from loopkin.study.sweep import grid_points

    rows = read_table(sweep)
    check_kept(sweep, rows, grid_points(["anthropomorphic"], [0.006, 0.009, 0.012], [0.8, 0.9, 1.0], [1.0]))
    with pytest.raises(InvalidInput, match=r"outside this grid \(vmax 1\)"):
        check_kept(sweep, rows, grid_points(["anthropomorphic"], [0.006, 0.012], [0.8], [1.0]))


@pytest.mark.parametrize("damage", ["truncated table", "not json", "json list", "garbage table"])
def test_a_corrupt_sweep_folder_is_one_line_naming_the_file(
    sweep: Path, damage: str, capsys: pytest.CaptureFixture[str]
) -> None:
    table, settings = sweep / "table.parquet", sweep / "study.json"
    if damage == "truncated table":
        table.write_bytes(table.read_bytes()[: table.stat().st_size // 2])
    elif damage == "garbage table":
        table.write_bytes(b"not parquet at all")
    elif damage == "not json":
        settings.write_text(settings.read_text()[:20])
    else:
        settings.write_text("[1, 2]")
    code, _, err = cli(capsys, *ARGS, "--out", str(sweep), "--resume")
    line = _one_line(err)
    named = table if "table" in damage else settings
    assert code == 2 and f"--resume: {named}" in line and "to start over, remove" in line, line


def test_a_scheduler_that_is_not_an_address_is_one_line(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    code, _, err = cli(capsys, *ARGS, "--out", str(tmp_path / "new"), "--scheduler", "notaurl")
    line = _one_line(err)
    assert code == 2 and "--scheduler: cannot connect to notaurl" in line and "simulations on" not in err, line
    assert not (tmp_path / "new").exists()


# --- exports and outputs ----------------------------------------------------------------------------------------

EXPORT = ["export", "--arm", "ur5", "--format", "rosbag"]


def test_rosbag_over_a_file_size_limit_is_one_line_and_leaves_nothing(tmp_path: Path) -> None:
    """Was exit 1 and an OSError traceback from rosbags' write_record (ulimit -f)."""
    done = _run(*EXPORT, "--out", str(tmp_path / "bag"), fsize=20_000)
    line = _one_line(done.stderr)
    assert done.returncode == 2 and f"--out: cannot write {tmp_path / 'bag'}: File too large" in line, line
    assert list(tmp_path.iterdir()) == []


def test_rosbag_in_a_folder_the_os_refuses_is_one_line(tmp_path: Path) -> None:
    """Was an OSError traceback from mkdtemp. As root chmod does not refuse; sysfs refuses a new folder to root."""
    parent = Path("/sys/kernel")
    try:
        os.mkdir(parent / ".loopkin-probe")
    except OSError:
        pass
    else:
        os.rmdir(parent / ".loopkin-probe")
        pytest.skip("this system lets us create folders in /sys/kernel")
    done = _run(*EXPORT, "--out", str(parent / "bag"))
    line = _one_line(done.stderr)
    assert done.returncode == 2 and "--out: cannot write /sys/kernel/bag:" in line, line


def test_a_killed_export_leaves_a_temporary_folder_the_next_one_removes(tmp_path: Path) -> None:
    """SIGKILL while the bag is being written leaves its `.NAME.PID.RANDOM.loopkin-tmp/` folder (nothing can
    remove it then); the next export into the folder removes it once its process is gone and it is stale (its time
    set back by STALE_AFTER here instead of waiting), and keeps a live process's and anything else."""
    from loopkin.output.files import STALE_AFTER

    process = start(
        *EXPORT, "--dt", "1e-4", "--out", str(tmp_path / "bag"), stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL
    )
    deadline = time.monotonic() + 120
    while not [p for p in tmp_path.iterdir() if p.name.endswith(TMP_SUFFIX)]:
        assert process.poll() is None and time.monotonic() < deadline, "the export ended before it was killed"
        time.sleep(0.005)
    process.send_signal(signal.SIGKILL)
    process.wait()
    (stale,) = (p for p in tmp_path.iterdir() if p.name.endswith(TMP_SUFFIX))
    assert stale.is_dir() and f".bag.{process.pid}." in stale.name
    live = tmp_path / f".other.{os.getpid()}.0123abcd{TMP_SUFFIX}"
    live.mkdir()
    mine = tmp_path / f".mine.{process.pid}.tmp"
    mine.mkdir()
    old = time.time() - 2 * STALE_AFTER
    for path in (stale, live, mine):
        os.utime(path, (old, old))
    done = _run(*EXPORT, "--out", str(tmp_path / "bag2"))
    assert done.returncode == 0, done.stderr
    assert not stale.exists() and live.exists() and mine.exists()
    assert (tmp_path / "bag2" / "metadata.yaml").is_file()


def test_compare_outputs_are_all_or_nothing_and_name_the_failing_option(tmp_path: Path) -> None:
    """--csv fits a 40 kB file-size limit, --figure does not: before, c.csv was left and the error named --out;
    now neither file, no temporary file, the error names --figure, and an existing CSV (with --force) is kept."""
    csv, png = tmp_path / "c.csv", tmp_path / "c.png"
    argv = ["compare", "--arm", "scara", "--csv", str(csv), "--figure", str(png)]
    done = _run(*argv, fsize=40_000)
    line = _one_line(done.stderr)
    assert done.returncode == 2 and f"--figure: cannot write {png}: File too large" in line, line
    assert list(tmp_path.iterdir()) == []
    csv.write_text("mine\n")
    done = _run(*argv, "--force", fsize=40_000)
    assert done.returncode == 2 and csv.read_text() == "mine\n" and not png.exists(), done.stderr
    assert _leftovers(tmp_path) == []
    done = _run(*argv, "--force")
    assert done.returncode == 0 and csv.read_text().startswith("arm,") and png.stat().st_size > 40_000, done.stderr


def test_an_output_set_takes_back_what_it_moved_when_a_later_move_fails(tmp_path: Path) -> None:
    """Commit order a, b: b's target turns into a folder after staging, so b cannot be moved; a (which replaced
    an existing file) is put back as it was, and no temporary or backup file is left."""
    a, b = tmp_path / "a.txt", tmp_path / "b.txt"
    a.write_text("old a")
    outputs = OutputSet()
    outputs.add(a, lambda h: h.write("new a"), parameter="csv", overwrite=True)
    outputs.add(b, lambda h: h.write("new b"), parameter="figure", overwrite=True)
    b.mkdir()
    with pytest.raises(InvalidInput, match=r"^figure: .* is a directory"):
        outputs.commit()
    assert a.read_text() == "old a" and b.is_dir()
    assert _leftovers(tmp_path) == []


# --- compare, limits, URDFs, clothoids ------------------------------------------------------------------------


@pytest.mark.parametrize(
    "options",
    [["--B", "0.54,0.53,1"], ["--B", "1e300,0,0"], ["--vmax", "1e-300"]],
)
def test_compare_refuses_what_plan_refuses_with_its_words(
    options: list[str], capsys: pytest.CaptureFixture[str]
) -> None:
    """Was exit 0 with an empty table (HTTP 200 with rows: [])."""
    plan_code, _, plan_err = cli(capsys, "plan", *options)
    code, out, err = cli(capsys, "compare", "--arm", "scara", *options)
    assert plan_code == code == 2 and out == ""
    assert _one_line(err).split("error: ", 1)[1] == _one_line(plan_err).split("error: ", 1)[1]


def test_service_compare_refuses_what_plan_refuses() -> None:
    from fastapi.testclient import TestClient

    from loopkin.service.app import create_app

    with TestClient(create_app(), base_url="http://127.0.0.1") as client:  # the Host allow-list
        for body in ({"B": [0.54, 0.53, 1.0]}, {"vmax": 1e-300}):
            plan, compare = client.post("/plan", json=body), client.post("/compare", json={**body, "arm": "scara"})
            assert plan.status_code == compare.status_code == 422, (compare.status_code, compare.text)
            assert compare.json()["error"]["message"] == plan.json()["error"]["message"]


def test_a_limits_fifo_is_refused_not_waited_on(tmp_path: Path) -> None:
    """Was blocked for ever on the read (the timeout makes a regression a failure)."""
    fifo = tmp_path / "limits.toml"
    os.mkfifo(fifo)
    done = _run("solve", "--arm", "scara", "--limits", str(fifo), timeout=60)
    line = _one_line(done.stderr)
    assert done.returncode == 2 and f"--limits: {fifo} is a FIFO; expected a regular TOML file" in line, line


def test_a_limits_file_of_another_arm_is_refused(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """The service refused `arm` of another arm; the CLI accepted it. The arm's own file is accepted."""
    from importlib import resources

    shipped = (resources.files("loopkin") / "limit_files" / "ur5.toml").read_text()
    path = tmp_path / "ur5.toml"
    path.write_text(shipped)
    code, _, err = cli(capsys, "solve", "--arm", "ur10", "--limits", str(path))
    line = _one_line(err)
    assert code == 2 and f"--limits: {path} is for arm 'ur5', not ur10" in line, line
    code, _, err = cli(capsys, "solve", "--arm", "ur5", "--limits", str(path))
    assert code in (0, 1) and "is for arm" not in err, err


SOLVE_URDF = ["solve", "--tool-frame", "tool"]


def test_a_urdf_that_urdfdom_rejects_is_one_line_without_its_stderr(tmp_path: Path) -> None:
    """A joint whose child link does not exist: urdfdom printed its own lines before loopkin's."""
    path = urdf_maker.write(
        tmp_path, extra='  <joint name="bad" type="fixed"><parent link="tool"/><child link="nowhere"/></joint>\n'
    )
    done = _run(*SOLVE_URDF, "--urdf", str(path))
    line = _one_line(done.stderr)
    assert done.returncode == 2 and "--urdf: testarm.urdf could not be loaded (" in line, line
    assert "nowhere" in line, line  # urdfdom's reason, in loopkin's line


@pytest.mark.parametrize("kind", ["directory", "fifo"])
def test_a_urdf_path_that_is_not_a_file_says_what_it_is(
    kind: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = tmp_path / "arm.urdf"
    path.mkdir() if kind == "directory" else os.mkfifo(path)
    code, _, err = cli(capsys, *SOLVE_URDF, "--urdf", str(path))
    line = _one_line(err)
    said = "is a directory" if kind == "directory" else "is not a regular file"
    assert code == 2 and f"--urdf: {path} {said}" in line and "does not exist" not in line, line


def test_a_missing_mesh_is_named(tmp_path: Path) -> None:
    """Said only "(From file: …assimp.cpp)"."""
    mesh = (
        '  <link name="shell"><visual><geometry><mesh filename="meshes/shell.stl"/></geometry></visual>'
        '</link>\n  <joint name="shell_joint" type="fixed"><parent link="link6"/><child link="shell"/>'
        "</joint>\n"
    )
    path = urdf_maker.write(tmp_path, extra=mesh)
    done = _run(*SOLVE_URDF, "--urdf", str(path))
    line = _one_line(done.stderr)
    assert done.returncode == 2 and "--urdf: testarm.urdf: mesh meshes/shell.stl not found" in line, line


def test_a_urdf_with_lower_above_upper_is_refused_at_load(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """Was accepted, then failed as an IK non-convergence."""
    path = tmp_path / "testarm.urdf"
    text = urdf_maker.test_arm_urdf()
    first = '<limit lower="-2.5" upper="2.5"'
    path.write_text(text.replace(first, '<limit lower="1.0" upper="-1.0"', 1))
    code, _, err = cli(capsys, *SOLVE_URDF, "--urdf", str(path))
    line = _one_line(err)
    assert code == 2 and "--urdf: joint j1 of testarm.urdf has lower limit 1 > upper -1" in line, line


@pytest.mark.parametrize(("option", "value"), [("--clothoid-length", "1e-300"), ("--jerk-max", "1e-200")])
def test_clothoids_that_overflow_are_one_line(option: str, value: str, capsys: pytest.CaptureFixture[str]) -> None:
    """Was a 35-line OverflowError traceback from paths/path.py chain (and HTTP 500). The front ends refuse these
    by the parameter table's lower bounds (loopkin.params.MIN_CLOTHOID_LENGTH, MIN_JERK) before planning."""
    for command in ("plan", "solve"):
        code, _, err = cli(capsys, command, "--transition", "clothoid", option, value)
        line = _one_line(err)
        assert code == 2 and f"error: {option}: {value} is out of range" in line, line


@pytest.mark.parametrize(("name", "value"), [("clothoid_length", 1e-300), ("jerk_max", 1e-200)])
def test_the_planner_itself_refuses_clothoids_that_overflow(name: str, value: float) -> None:
    """plan_polyline called directly (no parameter table in between) refuses the overflow in one InvalidInput
    naming the parameter, instead of an OverflowError."""
    from loopkin.errors import InvalidInput
    from loopkin.paths.polyline import plan_polyline

    with pytest.raises(InvalidInput) as refused:
        plan_polyline(
            [(0, 0, 1), (0.1, 0, 1), (0.1, 0.1, 1)], "loop", vmax=0.25, transition="clothoid", **{name: value}
        )
    assert refused.value.parameter == name and "overflow the float range" in str(refused.value), refused.value


def test_service_refuses_overflowing_clothoids_with_422() -> None:
    """Was a 500 on /plan (OverflowError in paths/path.py chain)."""
    from fastapi.testclient import TestClient

    from loopkin.service.app import create_app

    with TestClient(create_app(), base_url="http://127.0.0.1") as client:  # the Host allow-list
        for field, value in (("clothoid_length", 1e-300), ("jerk_max", 1e-200)):
            answer = client.post("/plan", json={"transition": "clothoid", field: value})
            assert answer.status_code == 422 and answer.json()["error"]["parameter"] == field, answer.text
