"""``loopkin`` command line. Each command lives in its own module (``loopkin.cli.plan`` …) with a ``register``
function that adds its sub-parser; :data:`COMMANDS` lists them in the order ``--help`` shows them.

Every expected failure is printed as one line on stderr, never a traceback. Exit status (README, "Exit codes"):
0 success; 1 a cross-check failed or the motion is infeasible (a joint limit exceeded, a point unreachable, a
singular configuration, an IK branch lost); 2 bad input or usage (including an output that cannot be written);
130 interrupted (Ctrl-C or SIGTERM: the command stops, and no output file is left half-written).
"""

from __future__ import annotations

import argparse
import contextlib
import os
import signal
import sys
import threading
from collections.abc import Callable, Sequence
from types import FrameType

from loopkin import __version__
from loopkin.cli import arms, compare, demo, export, fit, place, plan, replay, serve, solve, study
from loopkin.cli.common import (
    EXIT_INTERRUPTED,
    EXIT_USAGE,
    Parser,
    Parsers,
    arm_options,
    error_message,
    exit_status,
    one_line,
    plan_options,
)
from loopkin.errors import LoopkinError

#: The command modules, in the order of ``loopkin --help``. A new command is a module with ``register`` and one
#: entry here.
COMMANDS = (plan, solve, fit, place, compare, replay, export, demo, serve, study, arms)


def build_parser() -> argparse.ArgumentParser:
    parser = Parser(
        prog="loopkin",
        description="Loop-corner trajectories (Boryga 2014) mapped to joint space with Pinocchio. Exit status: 0 "
        "success, 1 a check failed or the motion is infeasible, 2 bad input, 130 interrupted.",
    )
    parser.add_argument("--version", action="version", version=f"loopkin {__version__}")
    commands = parser.add_subparsers(dest="command", required=True, parser_class=Parser, metavar="COMMAND")
    parsers = Parsers(plan=plan_options(), arm=arm_options())
    for command in COMMANDS:
        command.register(commands, parsers)
    return parser


#: Set by the signal handler: a KeyboardInterrupt that some C extension swallows still ends the command as
#: interrupted (exit 130) once control is back here.
_interrupted = threading.Event()


def _interrupt(signum: int, frame: FrameType | None) -> None:
    _interrupted.set()
    raise KeyboardInterrupt


def _install_signal_handlers() -> None:
    """SIGINT and SIGTERM both interrupt (KeyboardInterrupt → exit 130, temporary files removed on the way out);
    SIGINT even where the shell started us with it ignored. SIGXFSZ is ignored so that a file-size limit
    (``ulimit -f``) is an ordinary write error (EFBIG), reported in one line, instead of killing the process."""
    if sys.platform == "win32":
        return
    from contextlib import suppress

    with suppress(ValueError):  # not the main thread (main() called from a thread): leave the signals alone
        signal.signal(signal.SIGINT, _interrupt)
        signal.signal(signal.SIGTERM, _interrupt)
        signal.signal(signal.SIGXFSZ, signal.SIG_IGN)


def _silence_stdout() -> None:
    """Point standard output at /dev/null, so that the interpreter's last flush at exit cannot fail again."""
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
    except (OSError, ValueError):
        pass


def main(argv: Sequence[str] | None = None) -> int:
    _install_signal_handlers()
    command = "?"
    try:
        parser = build_parser()
        args = parser.parse_args(argv)
        command = args.command
        run: Callable[[argparse.Namespace], int] = args.run
        status = run(args)
        if _interrupted.is_set():
            raise KeyboardInterrupt
    except LoopkinError as error:
        print(error_message(command, error), file=sys.stderr)
        if error.parameter == "stdout":
            _silence_stdout()
        return exit_status(error)
    except BrokenPipeError:  # the reader went away (`loopkin solve | head`): stop quietly, as other tools do
        _silence_stdout()
        return 1
    except KeyboardInterrupt:
        print(f"loopkin {command}: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    try:  # what print() left in the buffer: a full or closed stdout fails here, not in the interpreter's exit
        sys.stdout.flush()
    except BrokenPipeError:
        _silence_stdout()
        return 1
    except OSError as error:
        print(
            one_line(f"loopkin {command}: error: stdout: cannot write standard output: {error.strerror}"),
            file=sys.stderr,
        )
        _silence_stdout()
        return EXIT_USAGE
    return status


def entry() -> None:
    """The console script and ``python -m loopkin.cli``: :func:`main`, then exit with its status. An interrupted
    command (status 130) leaves at once, without the interpreter's teardown of every loaded extension module
    (~0.2-0.4 s with Pinocchio loaded, more on a busy machine): its files are already cleaned up and its streams are
    flushed here."""
    status = main()
    if status == EXIT_INTERRUPTED:
        for stream in (sys.stdout, sys.stderr):
            with contextlib.suppress(Exception):
                stream.flush()
        os._exit(status)
    sys.exit(status)
