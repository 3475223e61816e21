"""``loopkin serve``: the HTTP/JSON API (``loopkin.service``) on loopback, until Ctrl-C or SIGTERM."""

from __future__ import annotations

import argparse
from typing import Any

from loopkin.cli.common import Parsers
from loopkin.service.run import DEFAULT_REQUEST_TIMEOUT


def _integer(text: str) -> int:
    try:
        return int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a whole number") from None


def _number(text: str) -> float:
    try:
        return float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None


def run(args: argparse.Namespace) -> int:
    from loopkin.service.run import serve

    serve(args.host, args.port, args.workers, request_timeout=args.request_timeout)
    return 0


def register(commands: Any, parsers: Parsers) -> None:
    serve = commands.add_parser("serve", help="serve the HTTP/JSON API (plan, solve, replay) on loopback")
    serve.add_argument("--host", default="127.0.0.1", metavar="ADDR",
                       help="address to listen on (default 127.0.0.1; the API has no authentication)")  # fmt: skip
    serve.add_argument("--port", type=_integer, default=8000, metavar="PORT", help="TCP port (default 8000; 0: any)")
    serve.add_argument("--workers", type=_integer, default=1, metavar="N", help="worker processes (default 1)")
    serve.add_argument("--request-timeout", type=_number, default=DEFAULT_REQUEST_TIMEOUT, metavar="S",
                       help="seconds a client has to send each whole request, headers and body (a slower one gets "
                       "408 and is disconnected), and to read on while its response waits to be sent (one that "
                       f"does not is disconnected) (default {DEFAULT_REQUEST_TIMEOUT:g})")  # fmt: skip
    serve.set_defaults(run=run)
