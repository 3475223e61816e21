"""What the ``loopkin`` commands share: the parser class, option parsers, the plan and arm options, and the
steps from parsed options to a plan and solved arms."""

from __future__ import annotations

import argparse
import re
import sys
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any, NoReturn

from loopkin import api
from loopkin.api import SAMPLES_PER_SEGMENT
from loopkin.errors import InvalidInput, LoopkinError, OutputError, TrajectoryError
from loopkin.paper import DEFAULT_DT, PAPER_B, PAPER_DELTA, PAPER_E, PAPER_M, PAPER_VMAX
from loopkin.params import (
    ALL_ARMS,
    ARM_ALIASES,
    ARM_NAMES,
    NEGATIVE_VALUE,
    PARAMS,
    SERVE_PARAMS,
    corner_strategies,
    flag,
    parse_float,
    parse_floats,
    parse_whole,
)
from loopkin.params.kinds import parse_pair

__all__ = [
    "DEFAULT_DT",
    "PAPER_B",
    "PAPER_DELTA",
    "PAPER_E",
    "PAPER_M",
    "PAPER_VMAX",
    "SAMPLES_PER_SEGMENT",
    "parse_whole",
]

#: Exit statuses (README, "Exit codes"): success; a cross-check failed or the motion is infeasible (a joint limit
#: exceeded, a point unreachable, a singular configuration, a branch lost); bad input or usage; interrupted.
EXIT_OK = 0
EXIT_FAILED = 1
EXIT_USAGE = 2
EXIT_INTERRUPTED = 130
#: ``--arm``'s choices: every registry name, its aliases, and "all" (the paper's three); from the parameter table.
ARM_CHOICES = (*ARM_NAMES, *ARM_ALIASES, ALL_ARMS)

#: API parameter names → the CLI's options: every row of the parameter table (:mod:`loopkin.params`), and the
#: options that are not request parameters. The library's messages name parameters (``vmax``); the CLI shows its
#: options instead (the subject of a message) or beside a hint (``related`` parameters).
FLAGS = {
    # start_time: the bag writer's message gives nanoseconds, where --start-time takes seconds; it keeps its name.
    **{name: param.flag for name, param in PARAMS.items() if name != "start_time"},
    **{name: param.flag for name, param in SERVE_PARAMS.items()},  # loopkin serve's settings
    "limits": "--limits",
    "csv": "--csv",
    "html": "--html",
    "out": "--out",
    "force": "--force",
    "resume": "--resume",
    "zmq_url": "--zmq-url",
    "view": "--view",
    "at": "--at",
    "path": "--B/--M/--E",
    "corner": "--corner",
    "urdf": "--urdf",
    "tool_frame": "--tool-frame",
    "lock": "--lock",
    "hold": "--hold",
    "home": "--home",
    "radius_figure": "--radius-figure",
    "figure": "--figure",
    "step": "--step",
    "scheduler": "--scheduler",
}


def one_line(text: str) -> str:
    """``text`` with every control character (newline, tab, escape…) written as its escape, so that a message
    stays one line whatever a path or a URL holds."""
    return "".join(c if c.isprintable() else c.encode("unicode_escape").decode("ascii") for c in text)


def error_message(command: str, error: LoopkinError, hint: str | None = None) -> str:
    """The one line the CLI prints for a library error: the parameter shown as its option (as the subject, and where
    what would be valid begins with it), every parameter name with an underscore as its option, the options that the
    hint's parameters are, control characters escaped; ``hint`` (a command that works) ends it where given."""
    text = str(error)
    parameter = error.parameter
    if parameter in FLAGS and parameter != "path" and text.startswith(f"{parameter}:"):
        text = FLAGS[parameter] + text[len(parameter) :]
        if parameter.islower():  # dt, transition: the value follows; B, M, E are the points of the path's words
            text = text.replace(f"; expected {parameter} ", f"; expected {FLAGS[parameter]} ", 1)
    text = _SNAKE_NAME.sub(lambda name: FLAGS[name[0]], text)
    flags = [FLAGS[name] for name in error.related if name in FLAGS]
    if flags:
        text += f" (options: {', '.join(dict.fromkeys(flags))})"
    from loopkin.errors import JointLimitExceeded

    if hint is not None:
        text += f"; {hint}"
    elif isinstance(error, JointLimitExceeded) and error.quantity != "position" and command in SPEED_HINTED:
        text += "; `loopkin fit` with the same options gives the fastest speed within every limit"
    return one_line(f"loopkin {command}: error: {text}")


#: A parameter name with an underscore (never an English word) as a whole word of a message, not inside a path,
#: a file name or a quoted value: the CLI shows it as its option (``given without corner_speed`` → ``given without
#: --corner-speed``). Names without one (``arm``, ``rate``) are words too; only a message's subject is rewritten.
_SNAKE_NAME = re.compile(
    r"(?<![\w./'\"-])("
    + "|".join(sorted((re.escape(name) for name in FLAGS if "_" in name), key=len, reverse=True))
    + r")(?![\w/'\"-]|\.\w)"
)

#: The commands whose joint-limit failures point at ``loopkin fit`` (the way to the fastest feasible speed).
SPEED_HINTED = ("solve", "replay", "demo", "export")


def exit_status(error: LoopkinError) -> int:
    """:data:`EXIT_FAILED` for an infeasible motion, :data:`EXIT_USAGE` for everything else."""
    return EXIT_FAILED if isinstance(error, TrajectoryError) else EXIT_USAGE


def emit(text: str) -> None:
    """Print ``text`` on standard output, flushed; a failing standard output (``> /dev/full``) is an
    :class:`~loopkin.errors.OutputError` (one line, exit 2) instead of a traceback at exit."""
    try:
        print(text, flush=True)
    except BrokenPipeError:
        raise
    except OSError as error:
        raise OutputError("stdout", "standard output", error.strerror or str(error)) from None


def report_failures(
    command: str, failures: Sequence[LoopkinError], advice: Callable[[LoopkinError], str | None] | None = None
) -> None:
    """One line on stderr for each arm that could not follow the plan, ending with ``advice(error)`` where given."""
    for error in failures:
        print(error_message(command, error, advice(error) if advice is not None else None), file=sys.stderr)


class Parser(argparse.ArgumentParser):
    """An argparse parser whose errors are one line on stderr and exit status 2, and that reads every value that
    starts with a minus sign and a number (``-0.1,0.2,1``, ``-0.1,0.4,0.9;0.5,0.5,1;…``, ``-1:1:3``) as an option's
    value, not as an option (:data:`loopkin.params.NEGATIVE_VALUE`)."""

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        kwargs.setdefault("formatter_class", HelpFormatter)
        super().__init__(*args, **kwargs)
        self._negative_number_matcher = NEGATIVE_VALUE

    def error(self, message: str) -> NoReturn:
        self.exit(EXIT_USAGE, one_line(f"{self.prog}: error: {message}") + "\n")


class HelpFormatter(argparse.HelpFormatter):
    """Shows every option's default, and the IK branches of each arm under ``--branch`` (read from the registry
    only when help is printed)."""

    def _get_help_string(self, action: argparse.Action) -> str:
        text = action.help or ""
        if action.dest == "branch":
            from loopkin.robots import ARM_NAMES, arm_spec

            listing = "; ".join(
                f"{name}: "
                + ", ".join(
                    b + (" (default)" if b == arm_spec(name).default_branch else "") for b in arm_spec(name).branches
                )
                for name in ARM_NAMES
            )
            return f"{text} [{listing}]"
        if "default" in text or action.default in (None, False, argparse.SUPPRESS) or not action.option_strings:
            return text
        default = action.default
        if isinstance(default, list):  # a repeatable option (action="append"): what it means to give none
            return f"{text} (default: none)" if not default else f"{text} (default: {', '.join(map(str, default))})"
        shown = ",".join(f"{v:g}" for v in default) if isinstance(default, tuple) else f"{default}"
        return f"{text} (default: {shown})"


def parse_numbers(text: str, counts: tuple[int, ...], expected: str) -> tuple[float, ...]:
    """Comma-separated floats, as many as one of ``counts``; else an argparse error naming what was ``expected``."""
    return parse_floats(text, counts, expected)


def parse_point(text: str) -> tuple[float, ...]:
    return parse_floats(text, (3,), "three numbers X,Y,Z in metres")


def parse_lock(text: str) -> tuple[str, float]:
    """``JOINT=VALUE`` (``--lock``, ``--hold``, ``--home``): :func:`loopkin.params.kinds.parse_pair`."""
    return parse_pair(text)


def parse_number(text: str) -> float:
    return parse_float(text)


def budget_from_args(args: argparse.Namespace) -> Any:
    """The :class:`~loopkin.budget.Budget` of ``--max-memory`` (else ``LOOPKIN_MAX_MEMORY``, else the default)."""
    from loopkin.budget import Budget

    return Budget.resolve(getattr(args, "max_memory", None))


def plan_options() -> Parser:
    """The options every command that plans a path shares (``parents=`` of each sub-parser), from the parameter
    table (:mod:`loopkin.params`)."""
    options = Parser(add_help=False)
    group = options.add_argument_group("plan (defaults: the paper's example, Table 1)")
    for name in ("B", "M", "E"):
        PARAMS[name].add_to(group)
    size = group.add_mutually_exclusive_group()
    PARAMS["delta"].add_to(size)
    PARAMS["radius"].add_to(size)
    PARAMS["vmax"].add_to(group)
    PARAMS["dt"].add_to(group)
    poly = options.add_argument_group("polylines (instead of B, M, E; see the README, 'Paths')")
    PARAMS["waypoints"].add_to(poly)
    which = poly.add_mutually_exclusive_group()
    which.add_argument("--corner", choices=corner_strategies(), help="the strategy at every corner (default loop)")
    PARAMS["corners"].add_to(which, default=None, help="one strategy per corner, in order")
    PARAMS["tolerance"].add_to(
        poly, help="blend size: largest distance from the corner point [m] (default 0.005), or --radius"
    )
    PARAMS["transition"].add_to(poly)
    length = poly.add_mutually_exclusive_group()
    PARAMS["clothoid_length"].add_to(length)
    PARAMS["jerk_max"].add_to(length)
    PARAMS["max_memory"].add_to(options.add_argument_group("resources"))
    return options


def arm_options() -> Parser:
    """The options every command that solves arms shares, from the parameter table (:mod:`loopkin.params`)."""
    options = Parser(add_help=False)
    group = options.add_argument_group("arms")
    for name in ("arm", "branch", "base", "ik", "orientation", "tool_rpy"):
        PARAMS[name].add_to(group)
    own = options.add_argument_group("your own arm")
    for name in ("urdf", "tool_frame", "lock", "package_dir", "hold", "home"):
        PARAMS[name].add_to(own)
    PARAMS["limits"].add_to(group)
    return options


def plan_request(args: argparse.Namespace) -> api.PlanRequest:
    """The path options as the service layer's request; ``--vmax`` and ``--transition`` not given stay None, for
    the request's one rule (:class:`loopkin.api.SolveRequest`: the one arm's own, else the paper's)."""
    corners = args.corners if args.corners is not None else args.corner  # None: not given (the loop)
    return api.PlanRequest(
        B=args.B,
        M=args.M,
        E=args.E,
        delta=args.delta,
        radius=args.radius,
        vmax=args.vmax,
        dt=args.dt,
        waypoints=args.waypoints,
        corners=corners,
        tolerance=args.tolerance,
        transition=args.transition,
        clothoid_length=args.clothoid_length,
        jerk_max=args.jerk_max,
    )


def arms_from_args(args: argparse.Namespace, *, csv_holds_one_arm: bool = True) -> list[Any]:
    """Load every arm the arm options name (``--arm``: one, or all three; or ``--urdf``) on ``--base`` with
    ``--limits``, ``--home`` and ``--hold``, by the service layer's rules (:meth:`loopkin.api.SolveRequest.check`)."""
    from loopkin.errors import InvalidInput

    request = solve_request(args)
    try:
        request.check()
        if csv_holds_one_arm and getattr(args, "csv", None) is not None:
            request.require_one_arm("csv", "one CSV file holds one arm")
    except InvalidInput as error:
        raise _as_options(error) from None
    return request.load_arms()


def in_option_words(error: InvalidInput) -> InvalidInput:
    """``error`` (a rule of :mod:`loopkin.api` that names its parameter and ``related`` ones in what would be
    valid) with those names written as the CLI's options: ``rate HZ with format csv`` → ``--rate HZ with --format
    csv``."""
    valid = error.valid
    for name in (error.parameter, *error.related):
        if name is not None:
            valid = re.sub(rf"(?<![\w-]){re.escape(name)}\b", flag(name), valid)
    problem = error.problem
    for name in (error.parameter, *error.related):
        if name is not None:
            problem = re.sub(rf"^{re.escape(name)}\b", flag(name), problem)
    return InvalidInput(str(error.parameter), problem, valid)


def _as_options(error: Any) -> Any:
    """A request rule's :class:`InvalidInput` with the CLI's words for what would be valid."""
    from loopkin.errors import InvalidInput

    flag = f"--{str(error.parameter).replace('_', '-')}"
    if error.parameter in ("urdf", "tool_frame"):
        return InvalidInput(
            str(error.parameter),
            error.problem,
            "--urdf PATH --tool-frame NAME, without --arm, or --arm without --urdf options",
        )
    return InvalidInput(str(error.parameter), error.problem, f"{flag} together with a single --arm")


def solve_request(args: argparse.Namespace, *, validate: bool = True) -> api.SolveRequest:
    """The plan and arm options as the service layer's request."""
    return api.SolveRequest(
        path=plan_request(args),
        arm=args.arm,
        branch=args.branch,
        base=args.base,
        limits=getattr(args, "limits", None),
        validate=validate,
        ik=args.ik,
        orientation=args.orientation,
        tool_rpy=args.tool_rpy,
        urdf=args.urdf,
        tool_frame=args.tool_frame,
        lock=dict(args.lock) or None,
        package_dirs=tuple(args.package_dir),
        hold=_joint_values(args, "hold"),
        home=_joint_values(args, "home"),
    )


def _joint_values(args: argparse.Namespace, option: str) -> dict[str, float] | None:
    """``--hold``/``--home`` JOINT=VALUE pairs as a dict (None when absent); a joint named twice is refused."""
    from loopkin.errors import InvalidInput

    pairs = getattr(args, option, None) or []
    out: dict[str, float] = {}
    for name, value in pairs:
        if name in out:
            raise InvalidInput(option, f"joint {name!r} is named twice", f"each joint once in --{option}")
        out[name] = value
    return out or None


def solve_all(args: argparse.Namespace, *, validate: bool = True, keep_going: bool = False) -> api.SolveResult:
    """Plan, then solve every arm ``--arm`` names (one, or all) with the service layer's rules; ``--csv`` (where
    the command has it) holds one arm. ``keep_going``: an arm whose motion is infeasible goes into the result's
    ``failed`` instead of stopping the others."""
    return api.solve(checked_request(args, validate=validate), keep_going=keep_going, budget=budget_from_args(args))


def checked_request(args: argparse.Namespace, *, validate: bool = True) -> api.SolveRequest:
    """:func:`solve_request`, its rules checked (:meth:`loopkin.api.SolveRequest.check`; ``--csv``, where the
    command has it, holds one arm) and refused in the CLI's words."""
    from loopkin.errors import InvalidInput

    request = solve_request(args, validate=validate)
    try:
        request.check()
        if getattr(args, "csv", None) is not None:
            request.require_one_arm("csv", "one CSV file holds one arm")
    except InvalidInput as error:  # the service layer names parameters; here they are options
        raise _as_options(error) from None
    return request


def checks_table(solutions: Sequence[Any]) -> str:
    """Plain-text tables of every check and of the peaks of each arm against its limits."""
    from loopkin.output.records import CHECK_COLUMNS, PEAK_COLUMNS, check_rows, peak_rows, text_table

    return text_table(CHECK_COLUMNS, check_rows(solutions)) + "\n\n" + text_table(PEAK_COLUMNS, peak_rows(solutions))


@dataclass(frozen=True)
class Parsers:
    """The parent parsers a command can take its options from (``parents=[parsers.plan, parsers.arm]``)."""

    plan: Parser
    arm: Parser
