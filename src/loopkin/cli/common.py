"""What the ``loopkin`` commands share: the parser class, option parsers, the plan and arm options, and the
steps from parsed options to a plan and solved arms."""

from __future__ import annotations

import argparse
import re
import sys
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, NoReturn

from loopkin import api
from loopkin.api import DEFAULT_DT, PAPER_B, PAPER_DELTA, PAPER_E, PAPER_M, PAPER_VMAX, SAMPLES_PER_SEGMENT
from loopkin.errors import LoopkinError, OutputError, TrajectoryError

__all__ = ["DEFAULT_DT", "PAPER_B", "PAPER_DELTA", "PAPER_E", "PAPER_M", "PAPER_VMAX", "SAMPLES_PER_SEGMENT"]

#: Exit statuses (README, "Exit codes"): success; a cross-check failed or the motion is infeasible (a joint limit
#: exceeded, a point unreachable, a singular configuration, a branch lost); bad input or usage; interrupted.
EXIT_OK = 0
EXIT_FAILED = 1
EXIT_USAGE = 2
EXIT_INTERRUPTED = 130
#: The paper's three, the example-robot-data arms (names as in loopkin.arms.erd), and "all" (the paper's three).
ARM_CHOICES = ("anthropomorphic", "scara", "cartesian", "ur3", "ur5", "ur10", "panda", "xarm7", "kinova", "z1",
               api.ALL_ARMS)  # fmt: skip

#: API parameter names → the CLI's options. The library's messages name parameters (``vmax``); the CLI shows its
#: options instead (the subject of a message) or beside a hint (``related`` parameters).
FLAGS = {
    "B": "--B",
    "M": "--M",
    "E": "--E",
    "delta": "--delta",
    "radius": "--radius",
    "vmax": "--vmax",
    "dt": "--dt",
    "arm": "--arm",
    "branch": "--branch",
    "base": "--base",
    "limits": "--limits",
    "csv": "--csv",
    "html": "--html",
    "out": "--out",
    "force": "--force",
    "resume": "--resume",
    "slowdown": "--slowdown",
    "zmq_url": "--zmq-url",
    "request_timeout": "--request-timeout",
    "view": "--view",
    "at": "--at",
    "path": "--B/--M/--E",
    "transition": "--transition",
    "corner": "--corner",
    "orientation": "--orientation",
    "tool_rpy": "--tool-rpy",
    "ik": "--ik",
    "urdf": "--urdf",
    "tool_frame": "--tool-frame",
    "lock": "--lock",
    "hold": "--hold",
    "home": "--home",
    "strategies": "--strategies",
    "radii": "--radii",
    "radius_figure": "--radius-figure",
    "objective": "--objective",
    "reach": "--reach",
    "yaw_range": "--yaw-range",
    "seed": "--seed",
    "maxiter": "--maxiter",
    "popsize": "--popsize",
}


def one_line(text: str) -> str:
    """``text`` with every control character (newline, tab, escape…) written as its escape, so that a message
    stays one line whatever a path or a URL holds."""
    return "".join(c if c.isprintable() else c.encode("unicode_escape").decode("ascii") for c in text)


def error_message(command: str, error: LoopkinError, hint: str | None = None) -> str:
    """The one line the CLI prints for a library error: the parameter shown as its option, the options that the
    hint's parameters are, control characters escaped; ``hint`` (a command that works) ends it where given."""
    text = str(error)
    parameter = error.parameter
    if parameter in FLAGS and parameter != "path" and text.startswith(f"{parameter}:"):
        text = FLAGS[parameter] + text[len(parameter) :]
    flags = [FLAGS[name] for name in error.related if name in FLAGS]
    if flags:
        text += f" (options: {', '.join(dict.fromkeys(flags))})"
    from loopkin.errors import JointLimitExceeded

    if hint is not None:
        text += f"; {hint}"
    elif isinstance(error, JointLimitExceeded) and error.quantity != "position" and command in SPEED_HINTED:
        text += "; `loopkin fit` with the same options gives the fastest speed within every limit"
    return one_line(f"loopkin {command}: error: {text}")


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


#: One number as Python's float() reads it, for options whose value starts with a minus sign.
_NUMBER = r"[-+]?(?:\d+\.?\d*(?:[eE][-+]?\d+)?|\.\d+(?:[eE][-+]?\d+)?|inf|nan|infinity)"


class Parser(argparse.ArgumentParser):
    """An argparse parser whose errors are one line on stderr and exit status 2, and that reads ``-0.1,0.2,1`` (a
    list of numbers with a leading minus) as an option's value, not as an option."""

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        kwargs.setdefault("formatter_class", HelpFormatter)
        super().__init__(*args, **kwargs)
        self._negative_number_matcher = re.compile(rf"^-{_NUMBER}(?:,\s*{_NUMBER})*$", re.IGNORECASE)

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
                f"{name}: " + ", ".join(b + (" (default)" if b == arm_spec(name).default_branch else "")
                                        for b in arm_spec(name).branches)
                for name in ARM_NAMES
            )  # fmt: skip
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
    try:
        values = tuple(float(p) for p in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not numbers; expected {expected}") from None
    if len(values) not in counts:
        raise argparse.ArgumentTypeError(f"{text!r} has {len(values)} values; expected {expected}")
    return values


def parse_point(text: str) -> tuple[float, ...]:
    return parse_numbers(text, (3,), "three numbers X,Y,Z in metres")


def parse_base(text: str) -> tuple[float, ...]:
    return parse_numbers(text, (3, 4, 6), "X,Y,Z or X,Y,Z,YAW or X,Y,Z,ROLL,PITCH,YAW (m, rad)")


def parse_rpy(text: str) -> tuple[float, ...]:
    return parse_numbers(text, (3,), "three angles ROLL,PITCH,YAW in radians")


def parse_lock(text: str) -> tuple[str, float]:
    name, sep, value = text.partition("=")
    try:
        number = float(value)
    except ValueError:
        number = float("nan")
    if not sep or not name or number != number or abs(number) == float("inf"):
        raise argparse.ArgumentTypeError(f"{text!r} is not JOINT=VALUE with a finite value (rad or m)")
    return name, number


def parse_whole(
    text: str,
    minimum: int | None = None,
    maximum: int | None = None,
    *,
    noun: str = "a whole number",
    below: str = " is too few; expected",
) -> int:
    """An integer, ≥ ``minimum`` and ≤ ``maximum`` where given; else an argparse error: ``'TEXT' is not {noun}``,
    with both bounds ``'TEXT' is out of range; expected MIN to MAX``, else ``'TEXT'{below} at least MIN``. (A range
    the command checks itself, with its own words, is left to it: no bounds.)"""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not {noun}") from None
    if minimum is not None and maximum is not None:
        if not minimum <= value <= maximum:
            raise argparse.ArgumentTypeError(f"{text!r} is out of range; expected {minimum} to {maximum}")
    elif minimum is not None and value < minimum:
        raise argparse.ArgumentTypeError(f"{text!r}{below} at least {minimum}")
    return value


def parse_number(text: str) -> float:
    try:
        return float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None


def parse_waypoints(text: str) -> tuple[tuple[float, ...], ...]:
    """``X,Y,Z;X,Y,Z;…`` as points (at least three)."""
    points = tuple(parse_numbers(p, (3,), "X,Y,Z;X,Y,Z;… (three numbers per waypoint, in metres)")
                   for p in text.split(";") if p.strip())  # fmt: skip
    if len(points) < 3:
        raise argparse.ArgumentTypeError(f"{text!r} has {len(points)} waypoint(s); expected at least 3")
    return points


def parse_strategies(text: str) -> tuple[str, ...]:
    """``loop,stop,blend,…``: one corner strategy each."""
    from loopkin.paths.strategies import strategy_names

    known = strategy_names()
    names = tuple(p.strip() for p in text.split(","))
    for name in names:
        if name not in known:
            raise argparse.ArgumentTypeError(f"{name!r} is not a corner strategy; expected {', '.join(known)}")
    return names


def plan_options() -> Parser:
    """The options every command that plans a path shares (``parents=`` of each sub-parser)."""
    options = Parser(add_help=False)
    group = options.add_argument_group("plan (defaults: the paper's example, Table 1)")
    group.add_argument("--B", type=parse_point, default=PAPER_B, metavar="X,Y,Z", help="start point B [m]")
    group.add_argument("--M", type=parse_point, default=PAPER_M, metavar="X,Y,Z", help="corner point M [m]")
    group.add_argument("--E", type=parse_point, default=PAPER_E, metavar="X,Y,Z", help="end point E [m]")
    size = group.add_mutually_exclusive_group()
    size.add_argument(
        "--delta", type=parse_number, metavar="D", help=f"distance M to loop centre O1 [m] (default {PAPER_DELTA})"
    )
    size.add_argument("--radius", type=parse_number, metavar="R", help="loop radius [m], instead of --delta")
    group.add_argument("--vmax", type=parse_number, metavar="V", help=f"loop speed v_max [m/s] "
                       f"(default: {PAPER_VMAX}), or the arm's own where 'loopkin arms' states one")  # fmt: skip
    group.add_argument("--dt", type=parse_number, default=DEFAULT_DT, metavar="DT", help="sample period [s]")
    poly = options.add_argument_group("polylines (instead of B, M, E; see the README, 'Paths')")
    poly.add_argument(
        "--waypoints",
        type=parse_waypoints,
        metavar="X,Y,Z;X,Y,Z;…",
        help="the path's waypoints [m], at least three (use --waypoints=… when the first is negative)",
    )
    which = poly.add_mutually_exclusive_group()
    which.add_argument(
        "--corner", choices=("loop", "blend", "stop"), help="the strategy at every corner (default loop)"
    )
    which.add_argument("--corners", type=parse_strategies, metavar="S,S,…", help="one strategy per corner, in order")
    poly.add_argument(
        "--tolerance",
        type=parse_number,
        metavar="EPS",
        help="blend size: largest distance from the corner point [m] (default 0.005), or --radius",
    )
    poly.add_argument(
        "--transition",
        choices=("none", "clothoid"),
        help="clothoids between straights and arcs of loops and blends (default: none), or the arm's own where "
        "'loopkin arms' states one",
    )
    length = poly.add_mutually_exclusive_group()
    length.add_argument("--clothoid-length", type=parse_number, metavar="L", help="clothoid length [m] "
                        "(default min(R, R·Θ/2))")  # fmt: skip
    length.add_argument("--jerk-max", type=parse_number, metavar="J", help="peak jerk on the clothoids [m/s³], "
                        "instead of --clothoid-length")  # fmt: skip
    return options


def arm_options() -> Parser:
    """The options every command that solves arms shares."""
    options = Parser(add_help=False)
    group = options.add_argument_group("arms")
    group.add_argument(
        "--arm",
        choices=ARM_CHOICES,
        default=api.ALL_ARMS,
        help="which arm (default: all = the paper's three, side by side; `loopkin arms` lists them)",
    )
    group.add_argument("--branch", metavar="NAME", help="IK branch to keep along the path (default: the paper's, "
                       "or the home pose's)")  # fmt: skip
    group.add_argument("--base", type=parse_base, metavar="X,Y,Z[,YAW|,R,P,Y]", help="base position [m] and turn "
                       "about z, or roll, pitch, yaw [rad] (one arm; default: the arm's default base)")  # fmt: skip
    group.add_argument("--ik", choices=("analytic", "numerical"), help="IK solver (one arm; default: the closed "
                       "form where the arm has one for the task)")  # fmt: skip
    group.add_argument("--orientation", choices=("fixed", "axis", "free"), help="tool task: hold the orientation "
                       "(default for >= 6 joints), only the tool z axis, or position only (one arm)")  # fmt: skip
    group.add_argument("--tool-rpy", type=parse_rpy, metavar="R,P,Y", help="tool orientation to hold, roll, pitch, "
                       "yaw [rad] in the world frame (default: z against the corner's upward normal, x along "
                       "B->M)")  # fmt: skip
    own = options.add_argument_group("your own arm")
    own.add_argument("--urdf", type=Path, metavar="PATH", help="a fixed-base serial arm's URDF (instead of --arm)")
    own.add_argument("--tool-frame", metavar="NAME", help="the URDF's tool frame (link or frame name)")
    own.add_argument("--lock", type=parse_lock, action="append", default=[], metavar="JOINT=VALUE",
                     help="remove a joint, fixed at VALUE [rad or m] (repeatable)")  # fmt: skip
    own.add_argument("--package-dir", action="append", default=[], metavar="DIR",
                     help="folder that package:// mesh paths resolve against, besides the URDF's own "
                     "(repeatable)")  # fmt: skip
    own.add_argument("--hold", type=parse_lock, action="append", default=[], metavar="JOINT=VALUE",
                     help="redundancy: hold this joint at VALUE [rad or m] (repeatable, held in this order, before "
                     "the arm's own hold list; also for the example-robot-data arms; default: the arm's own list "
                     "at its home values, hold_order in `loopkin arms --json`)")  # fmt: skip
    own.add_argument("--home", type=parse_lock, action="append", default=[], metavar="JOINT=VALUE",
                     help="set a joint of the home configuration (the IK's start; the default base follows it; "
                     "repeatable; also for the example-robot-data arms)")  # fmt: skip
    group.add_argument("--limits", type=Path, metavar="FILE", help="joint limits file (TOML, one table per joint) "
                       "merged over the URDF's and loopkin's own (one arm)")  # fmt: skip
    return options


def plan_request(args: argparse.Namespace) -> api.PlanRequest:
    """The path options as the service layer's request."""
    corners = args.corners if args.corners is not None else (args.corner or "loop")
    own = arm_plan_defaults(args)
    vmax = args.vmax if args.vmax is not None else float(own.get("vmax", PAPER_VMAX))
    transition = args.transition if args.transition is not None else str(own.get("transition", "none"))
    return api.PlanRequest(B=args.B, M=args.M, E=args.E, delta=args.delta, radius=args.radius, vmax=vmax,
                           dt=args.dt, waypoints=args.waypoints, corners=corners, tolerance=args.tolerance,
                           transition=transition, clothoid_length=args.clothoid_length,
                           jerk_max=args.jerk_max)  # fmt: skip


def arm_plan_defaults(args: argparse.Namespace) -> dict[str, float | str]:
    """The path options the one registry arm ``--arm`` names uses where the user gives none
    (:attr:`loopkin.arms.base.ArmSpec.plan_defaults`); empty for all arms, ``--urdf`` and commands without arms."""
    name = getattr(args, "arm", None)
    if name in (None, api.ALL_ARMS) or getattr(args, "urdf", None) is not None:
        return {}
    from loopkin.robots import arm_spec

    return dict(arm_spec(name).plan_defaults)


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


def _as_options(error: Any) -> Any:
    """A request rule's :class:`InvalidInput` with the CLI's words for what would be valid."""
    from loopkin.errors import InvalidInput

    flag = f"--{str(error.parameter).replace('_', '-')}"
    if error.parameter in ("urdf", "tool_frame"):
        return InvalidInput(str(error.parameter), error.problem, "--urdf PATH --tool-frame NAME, without --arm, "
                            "or --arm without --urdf options")  # fmt: skip
    return InvalidInput(str(error.parameter), error.problem, f"{flag} together with a single --arm")


def solve_request(args: argparse.Namespace, *, validate: bool = True) -> api.SolveRequest:
    """The plan and arm options as the service layer's request."""
    return api.SolveRequest(path=plan_request(args), arm=args.arm, branch=args.branch, base=args.base,
                            limits=getattr(args, "limits", None), validate=validate, ik=args.ik,
                            orientation=args.orientation, tool_rpy=args.tool_rpy, urdf=args.urdf,
                            tool_frame=args.tool_frame, lock=dict(args.lock) or None,
                            package_dirs=tuple(args.package_dir), hold=_joint_values(args, "hold"),
                            home=_joint_values(args, "home"))  # fmt: skip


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
    from loopkin.errors import InvalidInput

    request = solve_request(args, validate=validate)
    try:
        request.check()
        if getattr(args, "csv", None) is not None:
            request.require_one_arm("csv", "one CSV file holds one arm")
    except InvalidInput as error:  # the service layer names parameters; here they are options
        raise _as_options(error) from None
    return api.solve(request, keep_going=keep_going)


def checks_table(solutions: Sequence[Any]) -> str:
    """Plain-text tables of every check and of the peaks of each arm against its limits."""
    from loopkin.output.records import CHECK_COLUMNS, PEAK_COLUMNS, check_rows, peak_rows, text_table

    return text_table(CHECK_COLUMNS, check_rows(solutions)) + "\n\n" + text_table(PEAK_COLUMNS, peak_rows(solutions))


@dataclass(frozen=True)
class Parsers:
    """The parent parsers a command can take its options from (``parents=[parsers.plan, parsers.arm]``)."""

    plan: Parser
    arm: Parser
