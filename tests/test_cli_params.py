"""The parameter table (loopkin.params) as the CLI meets it: options made from its rows, one spelling per parameter
(old spellings kept as aliases), negative numbers accepted by every numeric option, one list syntax for every swept
option, one name per arm (aliases listed), and the table's bounds where planning would overflow."""

from __future__ import annotations

import argparse
import json
import warnings
from typing import Any

import pytest

from cli_run import run
from loopkin import api
from loopkin.cli import build_parser
from loopkin.params import (
    ARM_ALIASES,
    ARM_NAMES,
    COMPARE_STRATEGIES,
    MIN_CLOTHOID_LENGTH,
    MIN_JERK,
    MIN_SPEED,
    PARAMS,
    SERVE_PARAMS,
)


def _commands() -> dict[str, argparse.ArgumentParser]:
    """Every (sub)command's parser by its name (``study tracking`` for the nested one)."""
    parser = build_parser()
    out: dict[str, argparse.ArgumentParser] = {}
    for action in parser._subparsers._group_actions:  # type: ignore[union-attr]
        for name, sub in action.choices.items():
            out[name] = sub
            for inner in sub._actions:
                if isinstance(inner, argparse._SubParsersAction):
                    out.update({f"{name} {n}": p for n, p in inner.choices.items()})
    return out


#: Arguments each command needs besides the option under test.
REQUIRED = {"export": ["--format", "csv", "--out", "x.csv"]}
#: Negative values to try, simplest first: one number, a point, three waypoints, a range.
NEGATIVES = ("-1", "-0.1,0.2,1", "-0.1,0.4,0.9;0.5,0.5,1;0.5,0.6,1.2", "-1:1:3", "-1,2,3,4")


def _numeric(action: argparse.Action) -> bool:
    """Whether the option's values are numbers: its type turns "1" (or a point) into a number or numbers."""
    if action.type is None or not action.option_strings or action.choices is not None:
        return False
    for text in ("1", "1,2,3", "1,2,3;4,5,6;7,8,9", "1:2:3", "10"):
        try:
            value = action.type(text)  # type: ignore[operator]
        except (argparse.ArgumentTypeError, ValueError, TypeError):
            continue
        flat = value if isinstance(value, tuple) else (value,)
        flat = tuple(v for item in flat for v in (item if isinstance(item, tuple) else (item,)))
        return all(isinstance(v, int | float) and not isinstance(v, bool) for v in flat)
    return False


def _numeric_options() -> list[tuple[str, str]]:
    out = []
    for command, parser in _commands().items():
        for action in parser._actions:
            if _numeric(action):
                out.append((command, action.option_strings[0]))
    return out


def test_every_numeric_option_is_found() -> None:
    """The walk below finds the numeric options (so a new one is tested too): at least these."""
    found = set(_numeric_options())
    expected = {
        ("plan", "--waypoints"),
        ("plan", "--B"),
        ("solve", "--base"),
        ("solve", "--tool-rpy"),
        ("fit", "--fit-samples"),
        ("compare", "--radii"),
        ("place", "--seed"),
        ("replay", "--slowdown"),
        ("export", "--rate"),
        ("export", "--start-time"),
        ("serve", "--port"),
        ("study tracking", "--radius"),
        ("study tracking", "--stiffness"),
        ("study tracking", "--vmax"),
    }
    assert expected <= found, expected - found
    assert len(found) >= 60, len(found)


@pytest.mark.parametrize(("command", "option"), _numeric_options())
def test_every_numeric_option_takes_a_value_with_a_leading_minus(
    command: str, option: str, capsys: pytest.CaptureFixture[str]
) -> None:
    """argparse used to take ``-0.1,0.4,0.9;…`` or ``-1:1:3`` for an option ("expected one argument"). Now every
    value that starts with a minus and a number is the option's value: parsed to what its type makes of it where
    the type admits it, else refused by the type itself (in its words, naming the option)."""
    parser = build_parser()
    words = command.split()
    action = next(a for a in _commands()[command]._actions if option in a.option_strings)
    argv = [*words, *REQUIRED.get(command, [])]
    admitted = []
    for text in NEGATIVES:
        try:
            admitted.append((text, action.type(text)))  # type: ignore[misc]
        except (argparse.ArgumentTypeError, ValueError):
            continue
    if admitted:
        text, value = admitted[0]
        args = parser.parse_args([*argv, option, text])
        assert getattr(args, action.dest) == value
    else:  # the type refuses every negative (a count, a port): its own error, not "expected one argument"
        with pytest.raises(SystemExit):
            parser.parse_args([*argv, option, "-1"])
        err = capsys.readouterr().err
        assert f"argument {option}" in err and "expected one argument" not in err, err


def test_negative_waypoints_plan_without_an_equals_sign(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, err = run(capsys, "plan", "--json", "--waypoints", "-0.1,0.4,0.9;0.2,0.4,0.9;0.2,0.7,0.9")
    assert code == 0, err
    assert json.loads(out)["waypoints"][0] == [-0.1, 0.4, 0.9]


def test_a_real_option_after_an_option_is_still_an_option(capsys: pytest.CaptureFixture[str]) -> None:
    code, _, err = run(capsys, "plan", "--waypoints", "--json")
    assert code == 2 and "expected one argument" in err


@pytest.mark.parametrize("option", ["--radius", "--vmax", "--stiffness"])
def test_every_swept_option_takes_the_same_list_syntax(option: str) -> None:
    """``a,b,c``, ``start:stop:count`` and one number, for each swept option of ``study tracking`` (``--vmax
    0.2,0.25`` was refused while ``--stiffness 1,4`` took a list; ``--stiffness 1:4:2`` was refused)."""
    parser = build_parser()
    dest = option[2:]
    for text, values in (("0.2,0.25", (0.2, 0.25)), ("0.1:0.3:3", (0.1, 0.2, 0.30000000000000004)), ("0.25", (0.25,))):
        args = parser.parse_args(["study", "tracking", option, text])
        assert getattr(args, dest) == pytest.approx(values, rel=1e-15, abs=0)


def test_the_range_syntax_gives_the_values_it_gave_before() -> None:
    """study --radius/--vmax's ``A:B:N`` is read by one parser now; it gives exactly loopkin.study.sweep's values."""
    from loopkin.study.sweep import parse_range

    parser = build_parser()
    for text in ("0.004:0.024:6", "0.15:0.45:4", "0.006:0.012:2", "0.25"):
        assert parser.parse_args(["study", "tracking", "--radius", text]).radius == parse_range("radius", text)


def test_arm_names_are_the_registrys_and_aliases_are_accepted(capsys: pytest.CaptureFixture[str]) -> None:
    """The README's Jaco2 is ``--arm jaco2`` (an alias of ``kinova``) for every command and ``arms --limits``."""
    from loopkin.robots import ALL_ARM_NAMES

    assert tuple(ALL_ARM_NAMES) == ARM_NAMES and ARM_ALIASES == {"jaco2": "kinova"}
    for command in ("solve", "fit", "compare", "place", "replay", "plan"):
        if command == "plan":
            continue  # plan takes no arm
        assert build_parser().parse_args([command, "--arm", "jaco2"]).arm == "kinova"
    assert api.SolveRequest(arm="jaco2").arms == ("kinova",)
    code, out, err = run(capsys, "arms", "--limits", "jaco2", "--json")
    assert code == 0, err
    assert out == run(capsys, "arms", "--limits", "kinova", "--json")[1]


def test_loopkin_arms_lists_the_aliases(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, err = run(capsys, "arms")
    assert code == 0, err
    assert "aliases: jaco2 = kinova" in out.splitlines()


def test_the_compare_strategies_are_the_feasibility_layers() -> None:
    from loopkin.feasibility import STRATEGIES

    assert COMPARE_STRATEGIES == STRATEGIES


#: Options that are not the table's parameter of the same name: study's own sweep and summary tolerance, and
#: ``arms --limits NAME`` (an arm whose table to print, where ``--limits FILE`` elsewhere is a limits file).
NOT_THE_TABLES = {
    ("study tracking", "radius"),
    ("study tracking", "vmax"),
    ("study tracking", "tolerance"),
    ("study tracking", "arm"),
    ("arms", "limits"),
}


def test_cli_options_are_made_from_the_table() -> None:
    """Every option whose destination is a table parameter has the table's flag (and old spellings), default,
    type and help: the CLI cannot drift from the HTTP fields and the error words."""
    checked = 0
    for command, parser in _commands().items():
        for action in parser._actions:
            param = PARAMS.get(action.dest)
            if param is None or not action.option_strings or (command, action.dest) in NOT_THE_TABLES:
                continue
            assert action.option_strings == [param.flag, *(f"--{a.replace('_', '-')}" for a in param.cli_aliases)]
            made = param.kind.cli_options(param.metavar)  # what the row's kind gives argparse
            if action.dest != "corners":  # --corners: None means "not given" (compare refuses any given)
                default = param.default if param.default is not None else made.get("default")
                if param.arm_default:  # --vmax, --transition: None until the request is built (the arm's own)
                    default = None
                assert action.default == default, (command, action.dest)
            assert action.type == made.get("type"), (command, action.dest)
            if action.dest not in ("corners", "tolerance"):  # their CLI help names the CLI's own --corner, --radius
                own = (
                    f" (default: {param.default}), or the arm's own where 'loopkin arms' states one"
                    if param.arm_default
                    else ""
                )
                assert action.help == param.text(lambda name: PARAMS[name].flag) + own, (command, action.dest)
            checked += 1
    assert checked >= 150, checked


def test_old_spellings_still_work(capsys: pytest.CaptureFixture[str]) -> None:
    """``--samples`` (now ``--fit-samples``) on the CLI, ``samples=`` (now ``fit_samples=``) in Python, one
    release, with a DeprecationWarning."""
    parser = build_parser()
    assert parser.parse_args(["fit", "--samples", "300"]).fit_samples == 300
    assert parser.parse_args(["compare", "--fit-samples", "300"]).fit_samples == 300
    request = api.SolveRequest(arm="scara")
    with pytest.warns(DeprecationWarning, match="fit_samples"):
        (old,) = api.fit(request, samples=100)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        (new,) = api.fit(request, fit_samples=100)
    assert old.record() == new.record()
    from loopkin.errors import InvalidInput

    with pytest.raises(InvalidInput, match=r"^fit_samples: got 5"):
        api.fit(request, fit_samples=5)


@pytest.mark.parametrize(
    ("argv", "flag"),
    [
        (["--transition", "clothoid", "--clothoid-length", "1e-300"], "--clothoid-length"),
        (["--transition", "clothoid", "--jerk-max", "1e-200"], "--jerk-max"),
        (["--transition", "clothoid", "--clothoid-length", f"{MIN_CLOTHOID_LENGTH * 0.99:.17g}"], "--clothoid-length"),
        (["--transition", "clothoid", "--jerk-max", f"{MIN_JERK * 0.99:.17g}"], "--jerk-max"),
    ],
)
@pytest.mark.parametrize("command", ["plan", "solve", "fit", "compare"])
def test_tiny_clothoid_numbers_are_one_line_naming_the_option(
    command: str, argv: list[str], flag: str, capsys: pytest.CaptureFixture[str]
) -> None:
    """``--clothoid-length 1e-300`` and ``--jerk-max 1e-200`` were a 35-line OverflowError traceback
    (paths/path.py chain); now one line, exit 2, naming the option and the table's bounds."""
    extra = ["--arm", "scara"] if command != "plan" else []
    if command == "compare":
        argv = [a for a in argv if a not in ("--transition", "clothoid")]  # compare plans the clothoid loop itself
    code, out, err = run(capsys, command, *extra, *argv)
    assert code == 2 and out == "", err
    assert err.count("\n") == 1 and err.startswith(f"loopkin {command}: error: {flag}: "), err
    assert "out of range; expected a finite number from" in err


@pytest.mark.parametrize("argv", [["--vmax", "1e-300"], ["--B", "1e300,0,0"], ["--vmax", "-1"]])
def test_compare_refuses_what_plan_refuses(argv: list[str], capsys: pytest.CaptureFixture[str]) -> None:
    """``compare --vmax 1e-300`` or ``--B 1e300,0,0`` exited 0 with an empty table; now the table's (or the
    point's) bound, as ``plan`` says it."""
    code, out, err = run(capsys, "compare", "--arm", "scara", "--fit-samples", "100", *argv)
    assert code == 2 and out == "", err
    assert err.startswith(f"loopkin compare: error: {argv[0]}: ") and "out of range" in err, err
    assert err.partition(": error: ")[2] == run(capsys, "plan", *argv)[2].partition(": error: ")[2]


def test_the_slowest_speed_in_the_table_plans(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, err = run(capsys, "plan", "--json", "--vmax", repr(MIN_SPEED), "--dt", "100")
    assert code == 0, err
    assert json.loads(out)["timing"]["t_e"] > 1e4


def test_the_smallest_clothoid_length_in_the_table_plans(capsys: pytest.CaptureFixture[str]) -> None:
    """The bound refuses only what would not plan: at the bound itself the plan is made."""
    code, out, err = run(
        capsys, "plan", "--json", "--transition", "clothoid", "--clothoid-length", repr(MIN_CLOTHOID_LENGTH)
    )
    assert code == 0, err
    assert json.loads(out)["transition"] == "clothoid"


@pytest.mark.parametrize("given", [["--corner", "blend"], ["--corners", "loop"], ["--transition", "clothoid"]])
def test_compare_refuses_corners_by_the_one_rule(given: list[str], capsys: pytest.CaptureFixture[str]) -> None:
    """The rule lives in loopkin.api.compare only; the CLI words it with its options."""
    code, out, err = run(capsys, "compare", "--arm", "scara", *given)
    assert code == 2 and out == ""
    assert "compare plans every strategy itself" in err and "(options: --strategies)" in err, err


def _table_rows() -> list[Any]:
    return list(PARAMS.values())


@pytest.mark.parametrize("param", _table_rows(), ids=lambda p: p.name)
def test_every_row_is_complete(param: Any) -> None:
    """A row names its unit (or none), says what would be valid, and helps in one line."""
    assert param.expected and param.help and "\n" not in param.help
    assert param.flag == "--" + param.name.replace("_", "-")


def test_a_registered_strategy_is_a_choice_of_corners_at_once() -> None:
    """``--corners`` reads the strategy registry when it parses (Names kind), so a strategy registered from outside
    (tests/toy_strategy.py's ``dwell``) is accepted without touching the table; refused again once removed."""
    from loopkin.paths import strategies
    from toy_strategy import Dwell

    argv = ["plan", "--waypoints", "0,0,0;1,0,0;1,1,0;2,1,0", "--corners", "loop,dwell"]
    strategies.register(Dwell())
    try:
        assert build_parser().parse_args(argv).corners == ("loop", "dwell")
        assert "dwell" in PARAMS["corners"].kind.choices  # type: ignore[attr-defined]
    finally:
        strategies.unregister("dwell")
    with pytest.raises(SystemExit):
        build_parser().parse_args(argv)


@pytest.mark.parametrize(
    ("argv", "line"),
    [
        (
            ["plan", "--jerk-max", "5"],
            "loopkin plan: error: --transition: --clothoid-length / --jerk-max given "
            "without clothoid transitions; expected --transition clothoid",
        ),
        (
            ["replay", "--arm", "scara", "--speed-law", "fastest", "--corner-hold", "0.01"],
            "loopkin replay: error: "
            "--corner-hold: given without --corner-speed; expected --corner-speed V with --corner-hold D",
        ),
        (
            ["plan", "--speed-law", "fastest"],
            "loopkin plan: error: --arm: --speed-law fastest times the path for "
            "an arm; expected --arm NAME with --speed-law fastest",
        ),
        (
            ["serve", "--host", "0.0.0.0"],
            "loopkin serve: error: --host: 0.0.0.0 is reachable from other machines, and no token was given; "
            "expected a token (--token-file, or the environment variable LOOPKIN_TOKEN) or a loopback address such "
            "as 127.0.0.1 (options: --token-file)",
        ),
    ],
)
def test_refusals_name_options_not_python_names(
    argv: list[str], line: str, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    """The library's messages name parameters (``corner_speed``); the CLI prints each as its option wherever it
    appears, not only as the message's subject (before: ``given without corner_speed``, ``clothoid_length /
    jerk_max given``, ``expected transition clothoid``, ``serve: error: host:``)."""
    monkeypatch.delenv("LOOPKIN_TOKEN", raising=False)  # serve refuses 0.0.0.0 only without a token
    status, out, err = run(capsys, *argv)
    assert (status, out, err) == (2, "", line + "\n")
    for name in (*PARAMS, *SERVE_PARAMS):
        if "_" in name:
            assert name not in err
