"""``loopkin serve``'s options are made from their rows of the parameter table (loopkin.params.serve), like every
other command's, and the service runs with the same defaults the table states."""

from __future__ import annotations

import argparse

import pytest

from cli_run import run
from loopkin.cli import build_parser
from loopkin.params import SERVE_PARAMS, flag
from loopkin.service import defaults, security


def _serve_parser() -> argparse.ArgumentParser:
    parser = build_parser()
    for action in parser._subparsers._group_actions:  # type: ignore[union-attr]
        if "serve" in action.choices:
            return action.choices["serve"]  # type: ignore[no-any-return]
    raise AssertionError("no serve command")


def test_every_serve_option_is_its_row() -> None:
    options = [a for a in _serve_parser()._actions if a.option_strings and a.dest != "help"]
    assert [a.dest for a in options] == list(SERVE_PARAMS)  # every option has a row, every row an option
    for action in options:
        row = SERVE_PARAMS[action.dest]
        made = row.kind.cli_options(row.metavar)
        assert action.option_strings == [row.flag]
        assert action.help == row.text(flag), action.dest
        assert action.default == (row.default if row.default is not None else made.get("default")), action.dest
        assert action.type == made.get("type") and action.metavar == made.get("metavar"), action.dest


def test_the_service_runs_with_the_tables_defaults() -> None:
    """One fact in one place: the service's defaults are the rows' (not a second copy that could drift)."""
    args = build_parser().parse_args(["serve"])
    assert args.request_timeout == defaults.DEFAULT_REQUEST_TIMEOUT == SERVE_PARAMS["request_timeout"].default
    assert args.cpu_limit == security.DEFAULT_CPU_SECONDS == security.Settings().cpu_seconds
    assert (args.host, args.port, args.workers, args.token_file, args.allow_host) == ("127.0.0.1", 8000, 1, None, [])
    assert security.TOKEN_VARIABLE in SERVE_PARAMS["token_file"].help


@pytest.mark.parametrize(("option", "value"), [("--port", "eighty"), ("--workers", "1.5"), ("--cpu-limit", "x")])
def test_a_bad_serve_value_is_one_line_naming_the_option(
    option: str, value: str, capsys: pytest.CaptureFixture[str]
) -> None:
    code, out, err = run(capsys, "serve", option, value)
    assert code == 2 and out == ""
    assert err.count("\n") == 1 and f"{option}: {value!r} is not" in err, err
