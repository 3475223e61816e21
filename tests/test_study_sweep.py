"""The Dask sweep for real: a `dask scheduler` and one `dask worker` started as subprocesses on 127.0.0.1, the
LocalCluster default, and interrupt + resume; each table compared exactly with the same points evaluated in this
process. Points are cheap instances of the paper's loop (anthropomorphic arm, v_max 0.8-1 m/s, t_e ≈ 0.2-0.3 s,
h = 0.1 ms: 2000-3000 RK4 steps each)."""

from __future__ import annotations

import contextvars
import json
import math
import os
import shlex
import signal
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest

pytest.importorskip("distributed")

from cli_run import environment, run, run_ok, start
from loopkin.study.evaluate import COLUMNS, StudySettings
from loopkin.study.sweep import (
    WORKER_ENVIRONMENT,
    WORKER_MALLOC,
    batch_size,
    evaluate_in_process,
    grid_points,
    local_cluster,
    parse_range,
    read_table,
    run_sweep,
)

ARGS = ["--arm", "anthropomorphic", "--radius", "0.006:0.012:2", "--vmax", "0.8:1.0:2", "--stiffness", "1", "--quiet"]
POINTS = grid_points(["anthropomorphic"], [0.006, 0.012], [0.8, 1.0], [1.0])
DASK = str(Path(sys.executable).with_name("dask"))


@pytest.fixture(scope="module")
def expected() -> list[dict[str, Any]]:
    return evaluate_in_process(POINTS)


def _same(rows: list[dict[str, Any]], expected: list[dict[str, Any]]) -> None:
    """Exactly equal rows (same floats bit for bit: the same code on the same libraries), NaN equal to NaN."""
    assert len(rows) == len(expected)
    for row, want in zip(rows, expected, strict=True):
        for column in COLUMNS:
            a, b = row[column], want[column]
            assert a == b or (isinstance(a, float) and math.isnan(a) and math.isnan(b)), (column, a, b)


@pytest.fixture(scope="module")
def cluster(tmp_path_factory: pytest.TempPathFactory) -> Iterator[str]:
    """A real scheduler and one single-threaded worker, each its own process, on loopback, free ports (port 0;
    the scheduler writes its address to a scheduler file); the worker started as the README says, with the
    sweep's worker settings as environment variables."""
    folder = tmp_path_factory.mktemp("dask")
    scheduler_file = folder / "scheduler.json"
    # Without the malloc variables of this process (a nanny writes them into its parent's environment, and Dask
    # lets the environment override its configuration): the README's recipe alone must set them.
    env = {
        **{k: v for k, v in os.environ.items() if k not in WORKER_MALLOC},
        "OMP_NUM_THREADS": "1",
        **WORKER_ENVIRONMENT,
    }
    started: list[subprocess.Popen[bytes]] = []
    log = open(folder / "dask.log", "wb")  # noqa: SIM115 (closed in the teardown below)
    try:
        started.append(
            subprocess.Popen(
                [
                    DASK,
                    "scheduler",
                    "--host",
                    "127.0.0.1",
                    "--port",
                    "0",
                    "--no-dashboard",
                    "--scheduler-file",
                    str(scheduler_file),
                ],
                stdout=log,
                stderr=subprocess.STDOUT,
                env=env,
                cwd=folder,
            )
        )
        deadline = time.monotonic() + 60
        while not scheduler_file.exists():
            assert time.monotonic() < deadline, (folder / "dask.log").read_text()
            assert started[0].poll() is None, (folder / "dask.log").read_text()
            time.sleep(0.1)
        address = json.loads(scheduler_file.read_text())["address"]
        assert address.startswith("tcp://127.0.0.1:")
        started.append(
            subprocess.Popen(
                [
                    DASK,
                    "worker",
                    address,
                    "--nworkers",
                    "1",
                    "--nthreads",
                    "1",
                    "--host",
                    "127.0.0.1",
                    "--no-dashboard",
                ],
                stdout=log,
                stderr=subprocess.STDOUT,
                env=env,
                cwd=folder,
            )
        )
        from distributed import Client

        with Client(address, timeout="30s") as client:
            client.wait_for_workers(1, timeout=60)
            assert len(client.scheduler_info()["workers"]) == 1
        yield address
    finally:
        for process in reversed(started):
            process.terminate()
            try:
                process.wait(timeout=20)
            except subprocess.TimeoutExpired:
                process.kill()
                process.wait()
        log.close()


def _wakeups(dask_worker: Any) -> dict[str, float]:
    """A worker's periodic callbacks: name → interval [ms]."""
    return {name: callback.callback_time for name, callback in dask_worker.periodic_callbacks.items()}


def _malloc() -> tuple[dict[str, str | None], int]:
    """A worker's glibc malloc variables, and the page faults of making and freeing a 1 MiB array 20 times."""
    import resource

    import numpy as np

    before = resource.getrusage(resource.RUSAGE_SELF).ru_minflt
    for _ in range(20):
        np.ones(1 << 17)  # 1 MiB, written through: 256 fresh pages if it is a new mapping each time
    faults = resource.getrusage(resource.RUSAGE_SELF).ru_minflt - before
    return {name: os.environ.get(name) for name in WORKER_MALLOC}, faults


def _assert_quiet(client: Any) -> None:
    """Every worker runs with the sweep's settings: no statistical profiler (Dask's default samples every 10 ms),
    event-loop tick and memory monitor every 1000 ms (defaults 20 ms and 100 ms); and glibc's malloc keeps large
    freed blocks for reuse (WORKER_MALLOC). Under Dask's own MALLOC_TRIM_THRESHOLD_=65536 every 1 MiB array is a
    new mapping (20 x 256 = 5 120 page faults); with WORKER_MALLOC the first one's pages are reused: fewer than
    4 x 256 faults are allowed."""
    import cloudpickle

    module = sys.modules[__name__]
    cloudpickle.register_pickle_by_value(module)  # _wakeups by value: a worker cannot import the tests
    try:
        wakeups = client.run(_wakeups)
        malloc = client.run(_malloc)
    finally:
        cloudpickle.unregister_pickle_by_value(module)
    for address, callbacks in wakeups.items():
        assert "profile" not in callbacks, (address, callbacks)
        assert callbacks["tick"] == 1000 and callbacks["memory_monitor"] == 1000, (address, callbacks)
    for address, (variables, faults) in malloc.items():
        assert variables == {name: str(value) for name, value in WORKER_MALLOC.items()}, (address, variables)
        assert faults < 4 * 256, (address, faults)


def test_local_cluster_workers_get_the_sweep_settings(monkeypatch: pytest.MonkeyPatch) -> None:
    from distributed import Client

    for name in WORKER_MALLOC:  # as in a fresh process (Dask lets the environment override its configuration)
        monkeypatch.delenv(name, raising=False)
    with local_cluster(1) as cluster, Client(cluster) as client:
        _assert_quiet(client)


def test_sweep_on_a_running_cluster_equals_in_process(cluster: str, expected, tmp_path: Path, capsys) -> None:  # type: ignore[no-untyped-def]
    from distributed import Client

    with Client(cluster, timeout="30s") as client:
        _assert_quiet(client)  # the README's environment variables reach a `dask worker` started by hand
    out = tmp_path / "sweep"
    run_ok(capsys, "study", "tracking", *ARGS, "--scheduler", cluster, "--out", str(out))
    _same(read_table(out), expected)
    with (out / "table.csv").open() as handle:
        assert handle.readline().strip().split(",") == list(COLUMNS)
        assert len(handle.readlines()) == len(POINTS)
    assert (out / "heatmap_anthropomorphic_k1.png").stat().st_size > 0
    assert "anthropomorphic" in (out / "summary.md").read_text()


def test_sweep_on_the_default_local_cluster_equals_in_process(expected, tmp_path: Path, capsys) -> None:  # type: ignore[no-untyped-def]
    """Also: ``--quiet`` (in ARGS) hides the progress, not the result: the summary and where it was written."""
    out = tmp_path / "sweep"
    printed = run_ok(capsys, "study", "tracking", *ARGS, "--out", str(out))
    _same(read_table(out), expected)
    assert "4 evaluated" in printed and printed.rstrip().endswith(f"to {out}/"), printed


def test_interrupted_sweep_resumes_to_the_same_table(expected, tmp_path: Path) -> None:  # type: ignore[no-untyped-def]
    """Ctrl-C after two finished rows (a KeyboardInterrupt raised where the rows arrive), then --resume."""
    out = tmp_path / "sweep"
    seen: list[str] = []

    def interrupt_after_two(row: dict[str, Any]) -> None:
        seen.append(row["arm"])
        if len(seen) == 2:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        run_sweep(POINTS, out, workers=1, progress=False, on_row=interrupt_after_two)
    kept = read_table(out)
    assert len(kept) == 2  # what was done is on disk
    result = run_sweep(POINTS, out, workers=1, progress=False, resume=True)
    assert (result.evaluated, result.skipped) == (2, 2)
    _same(read_table(out), expected)


def test_refuses_a_used_folder_and_a_missing_scheduler(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    (tmp_path / "mine.txt").write_text("keep me")
    code, _, err = run(capsys, "study", "tracking", *ARGS, "--out", str(tmp_path))
    assert code == 2, err
    assert "not empty" in err and "(options: --resume)" in err and "--force" not in err, err  # it has no --force
    assert (tmp_path / "mine.txt").read_text() == "keep me"
    code, _, err = run(
        capsys, "study", "tracking", *ARGS, "--out", str(tmp_path / "new"), "--scheduler", "tcp://127.0.0.1:9"
    )
    assert code == 2 and "scheduler: cannot connect" in err, err
    assert not (tmp_path / "new").exists()  # nothing written before the cluster answers: a rerun needs no --resume


#: A longer sweep (16 points, ~0.1 s each) for the real-SIGINT test: with the 4 points above, an idle machine
#: finished the sweep between the first row on disk and the signal, and the test then tested nothing.
LONG_ARGS = [
    "--arm",
    "anthropomorphic",
    "--radius",
    "0.006:0.012:4",
    "--vmax",
    "0.8:1.0:4",
    "--stiffness",
    "1",
    "--quiet",
]
LONG_POINTS = grid_points(
    ["anthropomorphic"], parse_range("radius", "0.006:0.012:4"), parse_range("vmax", "0.8:1.0:4"), [1.0]
)


#: How long an interrupted sweep may take to stop [s]: a bound against hangs, not the measurement (0.41-0.53 s on
#: 2 cores at load ~4). Once, in a run of the whole file at load 8-12, this test failed with a bound of 1.5 s and
#: "WARNING" refused outright (which assertion was not kept; four reruns passed). What the fix changed is checked
#: exactly below: no warning about the cancelled task, nothing left in the scratch space.
STOP_SECONDS = 5.0


def test_ctrl_c_on_the_command_keeps_the_finished_rows(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """A real SIGINT to `loopkin study tracking` (1 worker) once the first rows are on disk: exit status 130, a
    one-line message, the finished rows kept; `--resume` then completes the same table. It stops within
    STOP_SECONDS (0.4-0.5 s measured; it was 2.2-3.6 s while the LocalCluster waited for the running evaluation)
    and without distributed's warnings, and leaves nothing in Dask's scratch space (its own here: the killed worker's
    folder and .dirlock file were left behind)."""
    out = tmp_path / "sweep"
    scratch = tmp_path / "scratch"
    process = start(
        "study",
        "tracking",
        *LONG_ARGS,
        "--workers",
        "1",
        "--out",
        str(out),
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        env=environment(DASK_TEMPORARY_DIRECTORY=str(scratch)),
    )
    deadline = time.monotonic() + 240
    while not (out / "table.csv").exists() or len((out / "table.csv").read_text().splitlines()) < 2:
        assert process.poll() is None, process.communicate()
        assert time.monotonic() < deadline
        time.sleep(0.05)
    signalled = time.monotonic()
    process.send_signal(signal.SIGINT)
    _, err = process.communicate(timeout=120)
    stopped = time.monotonic() - signalled
    assert process.returncode == 130, err
    assert stopped < STOP_SECONDS, f"{stopped:.2f} s to stop"
    assert "CancelledError" not in err, err  # a load-dependent "event loop was unresponsive" warning may remain
    assert (scratch / "dask-scratch-space").is_dir()  # the worker used this scratch space
    left = sorted(p.name for p in scratch.rglob("worker-*"))
    assert left == [], left
    kept = read_table(out)
    assert 1 <= len(kept) < len(LONG_POINTS), "the sweep finished before the interrupt: nothing was tested"
    assert f"{len(kept)} of {len(LONG_POINTS)} rows kept" in err
    run_ok(capsys, "study", "tracking", *LONG_ARGS, "--workers", "1", "--out", str(out), "--resume")
    _same(read_table(out), evaluate_in_process(LONG_POINTS))


def test_batch_size_aims_at_the_task_time_and_shares_the_tail() -> None:
    assert batch_size(None, 100, 4) == 1  # nothing timed yet
    assert batch_size(0.12, 100, 4, batch_seconds=0) == 1  # one point per batch
    assert batch_size(0.12, 100, 4) == 8  # int(1.0 / 0.12)
    assert batch_size(0.12, 10, 4) == 3  # ceil(10 / 4): the last tasks end together
    assert batch_size(5.0, 100, 4) == 1  # a point longer than a task: one per task
    assert batch_size(1e-12, 1, 4) == 1
    for per_point in (1e-6, 0.01, 0.3, 2.0):
        for remaining in (1, 2, 7, 50, 1000):
            for slots in (1, 2, 4, 16):
                n = batch_size(per_point, remaining, slots)
                assert 1 <= n <= max(1, -(-remaining // slots)), (per_point, remaining, slots, n)
                assert n == 1 or n * per_point <= 1.0, (per_point, remaining, slots, n)


def _task_sizes(sweep: Any) -> list[int]:
    """Run ``sweep(client)`` on a fresh 1-worker LocalCluster; the number of points of every task it ran (the
    ``+N`` ending the sweep's task keys, from the scheduler's task stream)."""
    from distributed import Client, get_task_stream

    with local_cluster(1) as cluster, Client(cluster) as client:
        with get_task_stream(client) as stream:
            sweep(client)
        keys = [str(record["key"]) for record in stream.data]
    assert keys and all(key.startswith("loopkin-study-") for key in keys), keys
    return [int(key.rsplit("+", 1)[1]) for key in keys]


def test_cheap_points_are_batched_into_longer_tasks_with_the_same_rows(tmp_path: Path) -> None:
    """16 points of ~0.1 s with tasks of 5 s aimed at: the first two tasks (one per slot: 1 worker thread, 2 in
    flight) hold one point each, to time them; later ones several, an even share of what is left at the end; every
    point once; the table equal to the in-process loop's. With ``batch_seconds=0`` every batch holds one point."""
    expected = evaluate_in_process(LONG_POINTS)
    sizes = _task_sizes(lambda c: run_sweep(LONG_POINTS, tmp_path / "a", progress=False, client=c, batch_seconds=5))
    assert sum(sizes) == len(LONG_POINTS) and sorted(sizes)[:2] == [1, 1] and max(sizes) >= 2, sizes
    assert len(sizes) < len(LONG_POINTS), sizes
    _same(read_table(tmp_path / "a"), expected)
    sizes = _task_sizes(lambda c: run_sweep(LONG_POINTS, tmp_path / "b", progress=False, client=c, batch_seconds=0))
    assert sizes == [1] * len(LONG_POINTS), sizes
    _same(read_table(tmp_path / "b"), expected)


def test_a_task_evaluates_its_points_in_an_empty_context(monkeypatch: pytest.MonkeyPatch) -> None:
    """evaluate_points evaluates in a new, empty contextvars.Context whatever its caller's context holds (a Dask
    task's holds the worker's variables), and returns the rows in order."""
    import loopkin.study.sweep as sweep

    seen: list[int] = []

    def evaluate(point: Any, settings: Any) -> dict[str, Any]:
        seen.append(len(contextvars.copy_context()))
        return {"radius": point.radius}

    monkeypatch.setattr(sweep, "evaluate", evaluate)
    caller = contextvars.copy_context()
    caller.run(contextvars.ContextVar("the caller's").set, 1)
    rows, seconds = caller.run(sweep.evaluate_points, POINTS, StudySettings())
    assert len(caller) >= 1 and seen == [0] * len(POINTS)
    assert [row["radius"] for row in rows] == [p.radius for p in POINTS] and seconds >= 0


def test_readme_gives_the_worker_settings_for_a_cluster() -> None:
    """The docs' `dask worker` command (docs/howto/study.md, moved from the README), read as the shell reads it,
    sets exactly WORKER_ENVIRONMENT."""
    page = (Path(__file__).parents[1] / "docs" / "howto" / "study.md").read_text()
    shell = [block.split("```")[0].replace("\\\n", " ") for block in page.split("```sh\n")[1:]]
    commands = [line for block in shell for line in block.splitlines() if "dask worker tcp://" in line]
    assert len(commands) == 1, "one dask worker command in the sh blocks"
    words = shlex.split(commands[0])
    settings = dict(word.split("=", 1) for word in words[: words.index("dask")])
    assert settings == WORKER_ENVIRONMENT


def test_a_failing_gather_is_raised_not_waited_for(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """A gather that fails (here the client's ``_gather`` raising the AssertionError tornado raised once in
    bench_study.py) ends the sweep with that error and the finished rows on disk. With ``as_completed(...,
    with_results=True)`` the error was lost inside the event loop and the sweep waited for ever
    (dask/distributed#7331); the sweep runs in a thread here so that such a hang fails the test after 120 s."""
    import threading

    from distributed import Client, LocalCluster

    failures = {"left": 1}
    real_gather = Client._gather

    async def failing_gather(self: Any, *args: Any, **kwargs: Any) -> Any:
        if failures["left"]:
            failures["left"] -= 1
            raise AssertionError("injected: a failed write on the scheduler comm")
        return await real_gather(self, *args, **kwargs)

    monkeypatch.setattr(Client, "_gather", failing_gather)
    outcome: dict[str, BaseException | None] = {}
    in_process = LocalCluster(
        n_workers=1,
        threads_per_worker=1,
        processes=False,
        protocol="tcp",
        host="127.0.0.1",
        scheduler_port=0,
        dashboard_address="127.0.0.1:0",
    )
    with in_process as cluster, Client(cluster) as client:

        def sweep() -> None:
            try:
                run_sweep(POINTS[:2], tmp_path / "sweep", progress=False, client=client)
                outcome["error"] = None
            except BaseException as error:  # the test inspects whatever the sweep raised
                outcome["error"] = error

        thread = threading.Thread(target=sweep, daemon=True)
        thread.start()
        thread.join(timeout=120)
        assert not thread.is_alive(), "the sweep hung after a failed gather"
    assert isinstance(outcome["error"], AssertionError) and "injected" in str(outcome["error"])
    assert (tmp_path / "sweep" / "table.parquet").is_file()  # flushed on the way out (the rows gathered so far)
