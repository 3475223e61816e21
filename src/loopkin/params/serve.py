"""The rows of ``loopkin serve``'s options: where the HTTP service listens, how many workers, its time and CPU
limits, its token and the Host names it answers. They are settings of the server, not request parameters: the CLI
makes its options from them (:meth:`~loopkin.params.row.Param.add_to`); no request model has them as fields, so
they are not in :data:`loopkin.params.EXPECTED`. The service reads its defaults from here
(:mod:`loopkin.service.defaults`, :mod:`loopkin.service.security`).

Example
-------
>>> SERVE_PARAMS["port"].flag, SERVE_PARAMS["port"].default, SERVE_PARAMS["cpu_limit"].default
('--port', 8000, 30.0)
"""

from __future__ import annotations

from loopkin.params.kinds import Kind, Number, Texts, Whole
from loopkin.params.row import Param

#: Seconds a client has to send one whole request: request line, headers and body (slowloris) [s].
DEFAULT_REQUEST_TIMEOUT = 10.0
#: The CPU time one request may use by default [s] (a default /place search takes ~1.7 s, a solve of the paper's
#: example at dt = 10 µs with its checks ~5 s on this machine).
DEFAULT_CPU_SECONDS = 30.0
#: The environment variable a token may be given in (instead of ``--token-file``).
TOKEN_VARIABLE = "LOOPKIN_TOKEN"

_SECONDS = "a finite number > 0 [s]"
SERVE_ROWS = (
    Param(
        "host",
        Kind(),
        "address to listen on (default 127.0.0.1; any other address needs a token: {token_file})",
        "an address of this machine (any other than loopback needs a token)",
        default="127.0.0.1",
        metavar="ADDR",
    ),
    Param(
        "port",
        Whole(0, 65535, checked=False),
        "TCP port (default 8000; 0: any)",
        "a port in 0..65535 (0: any free port)",
        default=8000,
        metavar="PORT",
    ),
    Param(
        "workers",
        Whole(1, checked=False),
        "worker processes (default 1)",
        "a whole number of worker processes, at least 1",
        default=1,
        metavar="N",
    ),
    Param(
        "request_timeout",
        Number(),
        "seconds a client has to send each whole request, headers and body (a slower one gets 408 and is "
        "disconnected), and to read on while its response waits to be sent (one that does not is disconnected) "
        f"(default {DEFAULT_REQUEST_TIMEOUT:g})",
        _SECONDS,
        default=DEFAULT_REQUEST_TIMEOUT,
        metavar="S",
    ),
    Param(
        "token_file",
        Kind(),
        "a file whose first line is the bearer token every operation needs (Authorization: Bearer TOKEN; at least "
        f"16 characters); default: the environment variable {TOKEN_VARIABLE}, else none. Required when {{host}} is "
        "not loopback",
        "a readable text file",
        metavar="PATH",
    ),
    Param(
        "cpu_limit",
        Number(),
        "CPU seconds one request's work may use; a request that needs more is stopped and answered 422 "
        f"(default {DEFAULT_CPU_SECONDS:g})",
        _SECONDS,
        default=DEFAULT_CPU_SECONDS,
        metavar="S",
    ),
    Param(
        "allow_host",
        Texts(),
        "a Host header to answer besides localhost, 127.0.0.1, [::1] and the bound address (name, or name:port; "
        "repeatable), e.g. the name of a reverse proxy",
        "a name or name:port (no spaces)",
        metavar="NAME",
    ),
)
SERVE_PARAMS: dict[str, Param] = {p.name: p for p in SERVE_ROWS}
