"""What makes the service safe to expose: the settings a server runs with, and pure ASGI middleware that applies
them to every request before the app sees it.

One middleware, :class:`Guard` (outermost), does it all:

- every answer: ``X-Content-Type-Options: nosniff``, ``X-Frame-Options: DENY``,
  ``Referrer-Policy: no-referrer`` and a Content-Security-Policy on every answer, the errors of the other
  middleware included (the API's JSON: nothing may load; the documentation pages: their own scripts and styles,
  ``'self'`` only; the replay page: its inlined viewer, and nothing from the network).
- a ``Host`` header that is not one of :attr:`Settings.hosts` gets 400 (DNS rebinding: a
  web page whose name points at 127.0.0.1 must not reach a loopback service).
- when the server has a token (``--token-file``, ``LOOPKIN_TOKEN``), every request but the
  documentation and a plain ``/health`` needs ``Authorization: Bearer TOKEN`` (compared in constant time), else
  401 with ``WWW-Authenticate: Bearer``.

The settings travel from ``loopkin serve`` to its worker processes in the environment variable
:data:`SETTINGS_VARIABLE` (uvicorn's workers build the app from an import string, with no arguments).
"""

from __future__ import annotations

import hmac
import json
import math
import os
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

from loopkin.errors import InvalidInput
from loopkin.params.serve import DEFAULT_CPU_SECONDS as DEFAULT_CPU_SECONDS  # the table's (cpu_limit's default)
from loopkin.params.serve import TOKEN_VARIABLE as TOKEN_VARIABLE  # the variable a token may be given in

if TYPE_CHECKING:  # the CLI reads this module's defaults without the service extra installed
    from starlette.types import ASGIApp, Message, Receive, Scope, Send

#: The environment variable ``loopkin serve`` hands its settings to the workers in (JSON; see :class:`Settings`).
SETTINGS_VARIABLE = "LOOPKIN_SERVICE_SETTINGS"
#: The names of this machine a loopback server answers to (with its port) by default.
LOOPBACK_NAMES = ("localhost", "127.0.0.1", "[::1]")
MAX_CPU_SECONDS = 3600.0
#: Shortest token accepted [characters]: 16 random bytes as hex or base64 are 22 or more.
MIN_TOKEN_LENGTH = 16

#: Content-Security-Policy of the API's own answers (JSON, CSV, errors): nothing loads, nothing frames them.
API_POLICY = "default-src 'none'; frame-ancestors 'none'; base-uri 'none'; form-action 'none'"
#: ... of /docs and /redoc: their scripts and styles from this server only (Swagger UI and ReDoc set inline styles;
#: ReDoc runs a worker from a blob; Swagger UI draws its icons as data: images).
DOCS_POLICY = (
    "default-src 'self'; script-src 'self'; style-src 'self' 'unsafe-inline'; img-src 'self' data:; "
    "worker-src 'self' blob:; connect-src 'self'; font-src 'self' data:; object-src 'none'; "
    "frame-ancestors 'none'; base-uri 'none'; form-action 'none'"
)
#: ... of the replay page (its viewer is inlined in the page): inline scripts and styles, data and blob URLs, and
#: no connection to any server.
REPLAY_POLICY = (
    "default-src 'none'; script-src 'unsafe-inline' 'unsafe-eval'; style-src 'unsafe-inline'; "
    "img-src data: blob:; connect-src data: blob:; worker-src blob:; font-src data:; "
    "frame-ancestors 'none'; base-uri 'none'; form-action 'none'"
)
#: The paths whose answers are documentation pages (their policy: :data:`DOCS_POLICY`).
DOCS_PREFIXES = ("/docs", "/redoc")
#: Paths served without the token: the documentation (it describes the API; trying an operation needs the token).
OPEN_PATHS = ("/docs", "/redoc", "/openapi.json")


@dataclass(frozen=True)
class Settings:
    """How a server answers.

    Attributes
    ----------
    hosts : tuple of str
        The ``Host`` header values accepted, lower case: ``name:port``, or ``name`` for that name on any port.
    token : str or None
        The bearer token every request but the documentation needs (None: none needed).
    cpu_seconds : float
        The CPU time one request's work may take [s] (see :meth:`loopkin.service.app.Engine.run`).
    """

    hosts: tuple[str, ...] = LOOPBACK_NAMES
    token: str | None = None
    cpu_seconds: float = DEFAULT_CPU_SECONDS

    def to_environment(self) -> str:
        """These settings as the JSON of :data:`SETTINGS_VARIABLE`."""
        return json.dumps({"hosts": list(self.hosts), "token": self.token, "cpu_seconds": self.cpu_seconds})

    @classmethod
    def from_environment(cls) -> Settings:
        """The settings ``loopkin serve`` handed to this worker, else the defaults (:func:`local_settings`)."""
        text = os.environ.get(SETTINGS_VARIABLE)
        if not text:
            return local_settings()
        doc = json.loads(text)
        return cls(hosts=tuple(doc["hosts"]), token=doc["token"], cpu_seconds=float(doc["cpu_seconds"]))

    def allows(self, host: str) -> bool:
        """Whether a request with ``Host: host`` is answered: ``host`` is one of :attr:`hosts`, or its name (without
        the port) is."""
        host = host.lower()
        name, colon, port = host.rpartition(":")
        without_port = name if colon and port.isdigit() and not name.endswith(":") else host
        return host in self.hosts or without_port in self.hosts


def local_settings(cpu_seconds: float = DEFAULT_CPU_SECONDS) -> Settings:
    """The settings of an app made without ``loopkin serve`` (tests, embedding): the loopback names on any port,
    no token."""
    return Settings(hosts=LOOPBACK_NAMES, token=None, cpu_seconds=cpu_seconds)


def _host_name(host: str) -> str:
    """``host`` as it appears in a ``Host`` header: an IPv6 address in brackets."""
    return f"[{host}]" if ":" in host and not host.startswith("[") else host


def server_settings(
    bound_host: str,
    port: int,
    *,
    token: str | None,
    cpu_seconds: float = DEFAULT_CPU_SECONDS,
    extra_hosts: Iterable[str] = (),
) -> Settings:
    """The settings of a server bound to ``bound_host``:``port``: the ``Host`` values accepted are the loopback
    names and the bound address (for a wildcard address: only the loopback names) with the port, and ``extra_hosts``
    (``name`` or ``name:port``)."""
    names = list(LOOPBACK_NAMES)
    if bound_host not in ("0.0.0.0", "::", ""):
        names.append(_host_name(bound_host))
    hosts = [f"{name}:{port}".lower() for name in names]
    if port == 80:
        hosts += [name.lower() for name in names]
    hosts += [h.lower() for h in extra_hosts]
    return Settings(hosts=tuple(dict.fromkeys(hosts)), token=token, cpu_seconds=cpu_seconds)


def check_cpu_seconds(seconds: float) -> float:
    """``seconds`` if it is a valid CPU-time cap, else :class:`InvalidInput` naming ``cpu_limit``."""
    if not (math.isfinite(seconds) and 0 < seconds <= MAX_CPU_SECONDS):
        raise InvalidInput("cpu_limit", f"{seconds:g} s", f"a number of seconds > 0 and <= {MAX_CPU_SECONDS:g}")
    return seconds


def read_token(path: str | None) -> str | None:
    """The token of ``--token-file PATH`` (its first line, stripped), else of :data:`TOKEN_VARIABLE`, else None;
    :class:`InvalidInput` for a file that cannot be read or a token too short to be secret."""
    if path is not None:
        try:
            text = Path(path).read_text(encoding="utf-8")
        except (OSError, UnicodeError) as error:
            reason = getattr(error, "strerror", None) or str(error)
            raise InvalidInput("token_file", f"cannot read {path} ({reason})", "a readable text file") from None
        token, parameter = (text.splitlines() or [""])[0].strip(), "token_file"
    elif os.environ.get(TOKEN_VARIABLE):
        token, parameter = os.environ[TOKEN_VARIABLE].strip(), TOKEN_VARIABLE
    else:
        return None
    if len(token) < MIN_TOKEN_LENGTH or any(c.isspace() or not c.isprintable() for c in token):
        raise InvalidInput(
            parameter,
            f"a token of {len(token)} characters",
            f"at least {MIN_TOKEN_LENGTH} printable characters without spaces "
            "(e.g. python -c 'import secrets; print(secrets.token_urlsafe(32))')",
        )
    return token


def error_body(kind: str, parameter: str | None, problem: str, expected: str) -> bytes:
    """The JSON of the API's ``{"error": {...}}`` answer."""
    message = f"{parameter}: {problem}" if parameter else problem
    fields = {"kind": kind, "parameter": parameter, "problem": problem, "expected": expected, "message": message}
    return json.dumps({"error": fields}, ensure_ascii=False, separators=(",", ":")).encode()


async def send_error(send: Send, status: int, body: bytes, headers: Iterable[tuple[bytes, bytes]] = ()) -> None:
    """Send a whole JSON answer ``body`` with ``status`` (and ``headers``) on ``send``."""
    head = [(b"content-type", b"application/json"), (b"content-length", str(len(body)).encode()), *headers]
    await send({"type": "http.response.start", "status": status, "headers": head})
    await send({"type": "http.response.body", "body": body, "more_body": False})


def policy(path: str) -> str:
    """The Content-Security-Policy of the answer to ``path``."""
    if path == "/replay":
        return REPLAY_POLICY
    if any(path == p or path.startswith(p + "/") for p in DOCS_PREFIXES):
        return DOCS_POLICY
    return API_POLICY


def headers(path: str) -> list[tuple[bytes, bytes]]:
    """The headers :class:`Guard` adds to the answer to ``path``."""
    return [
        (b"x-content-type-options", b"nosniff"),
        (b"x-frame-options", b"DENY"),
        (b"referrer-policy", b"no-referrer"),
        (b"content-security-policy", policy(path).encode()),
    ]


def header_lines(path: str = "") -> bytes:
    """:func:`headers` as raw HTTP/1.1 header lines (for an answer written to the socket directly: the 408)."""
    return b"".join(key + b": " + value + b"\r\n" for key, value in headers(path))


_HEADERS = {
    path_policy: [*headers("")[:3], (b"content-security-policy", path_policy.encode())]
    for path_policy in (API_POLICY, DOCS_POLICY, REPLAY_POLICY)
}


class Guard:
    """Pure ASGI middleware, one layer for every request (each layer costs ~10 µs): the headers of the module
    docstring added to every answer that does not set them; then 400 for an HTTP/1.1 request without a ``Host``
    header (RFC 9112 §3.2: uvicorn's h11 parser refused it itself, httptools passes it on) or with one ``settings``
    does not allow; then, when ``settings`` has a token, 401 for a request without ``Authorization: Bearer TOKEN``
    (compared with :func:`hmac.compare_digest`), except on :data:`OPEN_PATHS` and a plain ``GET /health``."""

    def __init__(self, app: ASGIApp, settings: Settings) -> None:
        self.app = app
        self.settings = settings
        self.expected = None if settings.token is None else f"Bearer {settings.token}".encode()

    def _open(self, scope: Scope) -> bool:
        path = str(scope.get("path", ""))
        if path == "/health":
            return not scope.get("query_string")
        return any(path == p or path.startswith(p + "/") for p in OPEN_PATHS)

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] != "http":
            await self.app(scope, receive, send)
            return
        added = _HEADERS[policy(str(scope.get("path", "")))]

        async def with_headers(message: Message) -> None:
            if message["type"] == "http.response.start":
                present = {key.lower() for key, _ in message.get("headers", ())}
                message = {
                    **message,
                    "headers": [*message.get("headers", ()), *(h for h in added if h[0] not in present)],
                }
            await send(message)

        host = authorization = None
        for key, value in scope.get("headers", ()):
            if key == b"host":
                host = bytes(value)
            elif key == b"authorization":
                authorization = bytes(value)
        if host is None:
            if scope.get("http_version") == "1.1":
                problem = "an HTTP/1.1 request without a Host header"
                body = error_body("MalformedRequest", "Host", problem, "a Host header (RFC 9112 §3.2)")
                await send_error(with_headers, 400, body, [(b"connection", b"close")])
                return
        elif not self.settings.allows(host.decode("latin-1")):
            allowed = ", ".join(self.settings.hosts)
            body = error_body(
                "HostNotAllowed",
                "Host",
                "this server does not answer to that Host header",
                f"one of: {allowed} (the server's allow_host setting adds one)",
            )
            await send_error(with_headers, 400, body, [(b"connection", b"close")])
            return
        needed = self.expected is not None and not self._open(scope)
        if needed and not hmac.compare_digest(authorization or b"", self.expected or b""):
            problem = "a wrong token" if authorization else "no token"
            body = error_body(
                "Unauthorized",
                "Authorization",
                problem,
                "the header Authorization: Bearer TOKEN with the server's token",
            )
            await send_error(with_headers, 401, body, [(b"www-authenticate", b'Bearer realm="loopkin"')])
            return
        await self.app(scope, receive, with_headers)
