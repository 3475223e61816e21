"""``loopkin`` command line. Each command lives in its own module (``loopkin.cli.plan`` …) with a ``register``
function that adds its sub-parser; :data:`COMMANDS` lists them in the order ``--help`` shows them.

Every expected failure (bad input, unreachable path, existing output) is printed as one line on stderr and the
process exits with status 2; no traceback.
"""

from __future__ import annotations

import argparse
import os
import sys
from collections.abc import Callable, Sequence

from loopkin.cli import arms, compare, demo, export, fit, place, plan, replay, serve, solve, study
from loopkin.cli.common import EXIT_USAGE, Parser, Parsers, arm_options, plan_options
from loopkin.errors import LoopkinError

#: The command modules, in the order of ``loopkin --help``. A new command is a module with ``register`` and one
#: entry here.
COMMANDS = (plan, solve, fit, place, compare, replay, export, demo, serve, study, arms)


def build_parser() -> argparse.ArgumentParser:
    parser = Parser(prog="loopkin", description="loop-corner trajectories mapped to joint space with Pinocchio")
    commands = parser.add_subparsers(dest="command", required=True, parser_class=Parser, metavar="COMMAND")
    parsers = Parsers(plan=plan_options(), arm=arm_options())
    for command in COMMANDS:
        command.register(commands, parsers)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    run: Callable[[argparse.Namespace], int] = args.run
    try:
        return run(args)
    except LoopkinError as error:
        print(f"loopkin {args.command}: error: {error}", file=sys.stderr)
        return EXIT_USAGE
    except BrokenPipeError:  # the reader went away (`loopkin solve | head`): stop quietly, as other tools do
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 1
    except KeyboardInterrupt:
        print(f"loopkin {args.command}: interrupted", file=sys.stderr)
        return 130
