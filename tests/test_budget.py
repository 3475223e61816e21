"""The memory budget (loopkin.budget): its estimate against the peak RSS measured in fresh processes, the requests
that used to take the machine down refused quickly (each in a subprocess with an address-space limit and a
timeout, so that a regression fails the test instead of the machine), the largest value it names really fits, and
the option and environment variable that set it."""

from __future__ import annotations

import os
import re
import resource
import subprocess
import sys
import time
from pathlib import Path

import pytest
from fastapi.testclient import TestClient

from cli_run import environment, spawn
from cli_run import run as cli
from loopkin import api
from loopkin.budget import (
    DEFAULT_MAX_MEMORY,
    ENVIRONMENT,
    GIB,
    Budget,
    OverBudget,
    parse_size,
)
from loopkin.errors import InvalidInput

#: The address space a refused request may use (the interpreter, numpy, Pinocchio and the arms take ~1.5 GiB of
#: it); the requests below would need 5-10 000 GiB if they ran.
ADDRESS_SPACE = 6 * GIB
#: A refusal is a check before any work: well within this, even on a loaded machine [s].
REFUSAL_SECONDS = 60


def _env(**extra: str) -> dict[str, str]:
    return environment({k: v for k, v in os.environ.items() if k != ENVIRONMENT}, **extra)


def _limited() -> None:
    resource.setrlimit(resource.RLIMIT_AS, (ADDRESS_SPACE, ADDRESS_SPACE))


def _cli(*argv: str, env: dict[str, str] | None = None) -> tuple[int, str, str, float]:
    start = time.monotonic()
    done = spawn(*argv, env=env or _env(), preexec_fn=_limited, timeout=REFUSAL_SECONDS)
    return done.returncode, done.stdout, done.stderr, time.monotonic() - start


# --- calibration: estimate against the measured peak ---------------------------------------------------------

#: In a fresh process: a warm-up of the same kind (the libraries and the arm loaded), the peak reset
#: (``/proc/self/clear_refs``), then the measured request; prints its peak RSS above the RSS before it [bytes].
_MEASURE = """
import resource, sys
from loopkin import api
from loopkin.study.evaluate import StudyPoint, StudySettings, evaluate
kind, size, arm = sys.argv[1], float(sys.argv[2]), sys.argv[3]
request = api.SolveRequest(arm=arm)
def run(n, warm):
    if kind == "plan":
        api.plan(api.PlanRequest(dt=1e-3 if warm else n)).samples
    elif kind == "solve":
        api.solve(api.SolveRequest(arm=arm, path=api.PlanRequest(dt=1e-3 if warm else n)))
    elif kind == "fit":
        api.fit(request, fit_samples=200 if warm else int(n))
    else:
        evaluate(StudyPoint(arm, 0.009, 0.25, 1.0), StudySettings(h_max=1e-4 if warm else n))
def status(key):  # [bytes]
    line = next(l for l in open("/proc/self/status") if l.startswith(key + ":"))
    return int(line.split()[1]) * 1024
run(size, True)
with open("/proc/self/clear_refs", "w") as f:
    f.write("5")  # resets the peak (VmHWM) to the current RSS: the warm-up's and the imports' peaks do not count
before = status("VmRSS")
run(size, False)
print(status("VmHWM") - before)
"""

#: The paper's path lasts t_e = 0.8137 s (plan --json); its simulations take t_e / h steps.
T_E = 0.813681


def _measured(kind: str, size: float, arm: str) -> float:
    done = subprocess.run(
        [sys.executable, "-c", _MEASURE, kind, str(size), arm],
        capture_output=True,
        text=True,
        env=_env(),
        timeout=300,
        check=True,
    )
    return float(done.stdout.split()[-1])


@pytest.mark.parametrize(
    ("kind", "size", "arm", "joints"),
    [
        ("plan", 2e-6, "anthropomorphic", ()),  # 407 000 samples
        ("solve", 2e-5, "anthropomorphic", (3,)),  # 40 700 samples, analytic IK
        ("solve", 4e-5, "ur5", (6,)),  # 20 300 samples, 6 joints
        ("fit", 50_000, "anthropomorphic", (3,)),
        ("fit", 20_000, "ur5", (6,)),
        ("study", 2e-5, "anthropomorphic", (3,)),  # 40 700 RK4 steps
    ],
)
def test_the_estimate_bounds_the_measured_peak_within_3x(
    kind: str, size: float, arm: str, joints: tuple[int, ...]
) -> None:
    """measured ≤ estimate ≤ 3 × measured, the ratio the module docstring states (peak RSS growth in a fresh
    process after a warm-up; the estimate leaves out what the process already holds, so the study's worker base
    is left out here too)."""
    from loopkin.budget import JOINT_STEP_BYTES, STEP_BYTES, STEP_MARGIN

    budget = Budget(1 << 50)
    if kind in ("plan", "solve"):
        estimate = budget.check_samples(T_E, size, joints)
    elif kind == "fit":
        estimate = budget.check_fit(int(size), joints)
    else:
        estimate = T_E / size * STEP_MARGIN * (STEP_BYTES + JOINT_STEP_BYTES * joints[0])
    measured = _measured(kind, size, arm)
    assert measured > 5e6, f"{kind} {arm}: only {measured:.3g} B measured: too small to calibrate against"
    assert measured <= estimate <= 3 * measured, f"{kind} {arm}: estimate {estimate:.3g} B, measured {measured:.3g} B"


# --- refusals --------------------------------------------------------------------------------------------------

STUDY = ["study", "tracking", "--quiet", "--arm", "anthropomorphic"]


@pytest.mark.parametrize(
    ("argv", "option"),
    [
        (["fit", "--fit-samples", "1000000000"], "--fit-samples"),
        (["compare", "--samples", "10000000"], "--fit-samples"),  # the old spelling, named by the new
        (["solve", "--dt", "1e-7"], "--dt"),
        ([*STUDY, "--radius", "0.004:0.024:100000", "--vmax", "0.15:0.45:100000"], "points"),
        ([*STUDY, "--workers", "10000"], "--workers"),
        ([*STUDY, "--step", "1e-12"], "--step"),
    ],
)
def test_what_would_not_fit_is_refused_in_one_line_at_once(argv: list[str], option: str, tmp_path: Path) -> None:
    """Each of these ran out of memory, hung or printed a traceback before; now exit 2 in one line naming the
    option and the largest value that fits, before anything is allocated (under a 6 GiB address-space limit)."""
    if argv[0] == "study":
        argv = [*argv, "--out", str(tmp_path / "sweep")]
    code, _, err, seconds = _cli(*argv)
    assert code == 2, (code, err[-2000:])
    assert err.count("\n") == 1 and "Traceback" not in err, err
    assert f"error: {option}:" in err and "memory budget of 4 GiB" in err and "expected" in err, err
    assert "(options: --max-memory)" in err, err
    assert seconds < REFUSAL_SECONDS
    if argv[0] == "study":
        assert not (tmp_path / "sweep").exists()  # nothing written


def test_the_named_bound_fits_and_a_smaller_period_does_not() -> None:
    """`dt >= X` from the message of a refused plan: X is accepted by the same budget, X / 1.01 is not."""
    budget = Budget(64 << 20)
    with pytest.raises(OverBudget) as refused:
        api.plan(api.PlanRequest(dt=1e-6), budget=budget)
    smallest = float(re.search(r"dt >= ([0-9.e+-]+) s", refused.value.valid).group(1))  # type: ignore[union-attr]
    assert refused.value.estimate > budget.max_memory == refused.value.limit
    api.plan(api.PlanRequest(dt=smallest), budget=budget)  # fits: no error
    with pytest.raises(OverBudget):
        api.plan(api.PlanRequest(dt=smallest / 1.01), budget=budget)
    most = int(re.search(r"at most (\d+) samples", _fit_refusal(budget)).group(1))  # type: ignore[union-attr]
    budget.check_fit(most, [3])
    with pytest.raises(OverBudget):
        budget.check_fit(most + 1, [3])


def _fit_refusal(budget: Budget) -> str:
    with pytest.raises(OverBudget) as refused:
        budget.check_fit(10**9, [3])
    return refused.value.valid


def test_option_beats_variable_beats_default(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.delenv(ENVIRONMENT, raising=False)
    assert Budget.resolve().max_memory == DEFAULT_MAX_MEMORY == 4 * GIB
    monkeypatch.setenv(ENVIRONMENT, "512M")
    assert Budget.resolve().max_memory == 512 << 20
    assert Budget.resolve("2GiB").max_memory == 2 * GIB
    assert Budget.resolve(3 * GIB).max_memory == 3 * GIB
    monkeypatch.setenv(ENVIRONMENT, "lots")
    with pytest.raises(InvalidInput, match=f"^{ENVIRONMENT}: 'lots' is not a size"):
        Budget.resolve()
    assert [parse_size("s", t) for t in ("1e9", "8G", "1.5 GB", "1T")] == [10**9, 8 << 30, 3 << 29, 1 << 40]
    for bad in ("-1G", "12x", "1k", "inf"):
        with pytest.raises(InvalidInput):
            parse_size("s", bad)


def test_cli_option_and_variable_set_the_budget() -> None:
    """`plan --dt 1e-5` (81 000 samples, ~16 MB) fits the default; 8 MiB by the variable refuses it; the option
    overrides the variable (both ways)."""
    assert _cli("plan", "--dt", "1e-5")[0] == 0
    code, _, err, _ = _cli("plan", "--dt", "1e-5", env=_env(**{ENVIRONMENT: "8M"}))
    assert code == 2 and "--dt:" in err and "memory budget of 8 MiB" in err, err
    assert _cli("plan", "--dt", "1e-5", "--max-memory", "1G", env=_env(**{ENVIRONMENT: "8M"}))[0] == 0
    code, _, err, _ = _cli("plan", "--dt", "1e-5", "--max-memory", "8M")
    assert code == 2 and "memory budget of 8 MiB" in err, err
    code, _, err, _ = _cli("plan", "--max-memory", "12x")
    assert code == 2 and "--max-memory" in err and "not a size" in err, err
    code, _, err, _ = _cli("plan", env=_env(**{ENVIRONMENT: "12x"}))
    assert code == 2 and f"{ENVIRONMENT}: '12x' is not a size" in err, err


def test_the_service_answers_413_over_the_budget(monkeypatch: pytest.MonkeyPatch) -> None:
    """The service reads LOOPKIN_MAX_MEMORY too: a /solve of 40 700 samples on one arm (~43 MB estimated) under a
    16 MiB budget is 413 naming dt; the same request under the default budget is 200."""
    from loopkin.service.app import create_app

    body = {"arm": "anthropomorphic", "dt": 2e-5}
    with TestClient(create_app(), base_url="http://127.0.0.1") as client:  # the Host allow-list
        assert client.post("/solve", json=body).status_code == 200
        monkeypatch.setenv(ENVIRONMENT, "16M")
        answer = client.post("/solve", json=body)
    assert answer.status_code == 413, answer.text
    assert answer.json()["error"]["parameter"] == "dt" and "memory budget of 16 MiB" in answer.text, answer.text


def test_export_at_a_controller_rate_is_within_the_budget(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """`export --format csv --rate 10000` (8 138 samples of the UR5, ~13 MiB estimated) under a 10 MiB budget is
    refused naming --rate and the highest rate that fits; that rate is written; nothing is left by the refusal."""
    out = tmp_path / "ur5.csv"
    argv = ["export", "--arm", "ur5", "--format", "csv", "--out", str(out), "--max-memory", "10M"]
    code, _, err = cli(capsys, *argv, "--rate", "10000")
    assert code == 2 and "loopkin export: error: --rate: 10000 Hz gives" in err and err.count("\n") == 1, err
    assert not out.exists()
    highest = float(re.search(r"rate <= ([0-9.e+]+) Hz", err).group(1))  # type: ignore[union-attr]
    code, _, err = cli(capsys, *argv, "--rate", f"{highest:g}")
    assert code == 0 and out.is_file(), err
