"""The CLI's "this works" advice asks the error which arm a lower speed could help (``error.slower_arm``) instead
of testing the error's type and reading attributes it may not have."""

from __future__ import annotations

import argparse

import pytest

from loopkin import api
from loopkin.cli import build_parser
from loopkin.cli.advice import working_hint
from loopkin.errors import (
    BranchLost,
    InvalidInput,
    JointLimitExceeded,
    SingularConfiguration,
    UnreachablePoint,
)

AT = {"sample": 3, "t": 0.1}


def _limit(quantity: str) -> JointLimitExceeded:
    return JointLimitExceeded(arm="scara", joint="j1", quantity=quantity, value=2.0, limit=1.0, **AT)


@pytest.mark.parametrize("quantity", ["velocity", "acceleration", "jerk", "effort"])
def test_a_speed_dependent_limit_names_its_arm(quantity: str) -> None:
    assert _limit(quantity).slower_arm == "scara"


@pytest.mark.parametrize(
    "error",
    [
        _limit("position"),
        InvalidInput("vmax", "0 is out of range", "a positive speed"),
        UnreachablePoint(arm="scara", point=(9.0, 0.0, 0.0), distance=8.0, **AT),
        SingularConfiguration(arm="scara", condition=1e9, limit=1e6, **AT),
        BranchLost(arm="scara", branch="up", detail="merges", **AT),
    ],
    ids=lambda e: type(e).__name__ + getattr(e, "quantity", ""),
)
def test_what_a_lower_speed_cannot_cure_gets_no_advice(error: Exception, monkeypatch: pytest.MonkeyPatch) -> None:
    assert error.slower_arm is None  # type: ignore[attr-defined]

    def no_fit(*args: object, **kwargs: object) -> None:
        raise AssertionError("advice fitted a speed for an error no speed cures")

    monkeypatch.setattr(api, "fit", no_fit)
    args = build_parser().parse_args(["solve", "--arm", "scara"])
    assert working_hint("solve", args, error) is None  # type: ignore[arg-type]


def test_the_advice_fits_the_arm_the_error_names(monkeypatch: pytest.MonkeyPatch) -> None:
    """The arm the hint works on is the error's, not the command line's (``--arm all`` names no single arm)."""
    asked: list[str] = []

    def fit(request: api.SolveRequest, **kwargs: object) -> list[object]:
        asked.append(request.arm)
        return []

    monkeypatch.setattr(api, "fit", fit)
    args: argparse.Namespace = build_parser().parse_args(["solve", "--arm", "all"])
    with pytest.raises(ValueError):  # the stub's empty fit list: the call got as far as fitting the error's arm
        working_hint("solve", args, _limit("velocity"))
    assert asked == ["scara"]


def test_a_velocity_refusal_proposes_a_command_that_runs(capsys: pytest.CaptureFixture[str]) -> None:
    """End to end: the SCARA at 3 m/s exceeds a joint velocity limit; the hint's command (the fitted speed rounded
    down) solves with every check passed when run."""
    from cli_run import run

    code, _, err = run(capsys, "solve", "--arm", "scara", "--vmax", "3")
    assert code == 1 and "velocity" in err and "this works" in err, err
    proposed = err.split("`")[1].split()
    assert proposed[:4] == ["loopkin", "solve", "--arm", "scara"] and proposed[4] == "--vmax", proposed
    assert 0 < float(proposed[5]) < 3
    code, out, err = run(capsys, *proposed[1:])
    assert code == 0 and err == "" and "scara" in out, err
