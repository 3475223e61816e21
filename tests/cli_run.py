"""Test helper: run the loopkin CLI, in-process or in a fresh interpreter, with its exit status and what it
printed. Every test that runs the CLI goes through here.

In-process (the usual way; the pytest ``capsys`` fixture collects what it prints):

- :func:`run` ``(status, stdout, stderr)``; argparse's own errors exit through ``SystemExit``, whose code is the
  status;
- :func:`run_ok` asserts status 0 (the message is stderr) and returns stdout; :func:`run_json` parses it as JSON;
- :func:`run_redirected` is :func:`run` without ``capsys``, for fixtures wider than one test (``capsys`` is
  per test): it collects stdout and stderr itself.

In a fresh interpreter, only where the process itself is what is tested (signals, resource limits, exit status and
stderr of a new interpreter, ``-W error`` at import time, ``python -m loopkin``):

- :func:`spawn` runs ``python -m loopkin.cli ARGV`` to the end (:class:`subprocess.CompletedProcess`);
- :func:`start` starts it in the background (:class:`subprocess.Popen`);
- :func:`command` is the argument list both use, :func:`environment` their environment (this checkout's ``src``
  first on ``PYTHONPATH``).
"""

from __future__ import annotations

import contextlib
import io
import json
import os
import subprocess
import sys
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import pytest

from loopkin.cli import main

SRC = str(Path(__file__).resolve().parents[1] / "src")
#: The ``loopkin`` console script of this interpreter's environment (the command a user types).
LOOPKIN = str(Path(sys.executable).with_name("loopkin"))
#: A fresh interpreter's run may take this long before it is killed and the test fails [s].
TIMEOUT = 120.0


def run(capsys: pytest.CaptureFixture[str], *argv: str) -> tuple[Any, str, str]:
    """Run the CLI in-process; argparse's own errors exit through SystemExit, ours return the status."""
    code: Any
    try:
        code = main(list(argv))
    except SystemExit as stop:
        code = stop.code
    out, err = capsys.readouterr()
    return code, out, err


def run_ok(capsys: pytest.CaptureFixture[str], *argv: str) -> str:
    """Run the CLI in-process, assert it exits 0 (the message is what it wrote to stderr) and return its stdout."""
    code, out, err = run(capsys, *argv)
    assert code == 0, f"loopkin {' '.join(argv)} exited {code}: {err}"
    return out


def run_json(capsys: pytest.CaptureFixture[str], *argv: str) -> Any:
    """Run the CLI in-process, assert it exits 0 and return its stdout parsed as JSON (give ``--json``)."""
    return json.loads(run_ok(capsys, *argv))


def run_redirected(*argv: str) -> tuple[Any, str, str]:
    """:func:`run` without ``capsys``: ``sys.stdout`` and ``sys.stderr`` redirected to strings while it runs."""
    out, err = io.StringIO(), io.StringIO()
    code: Any
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            code = main(list(argv))
        except SystemExit as stop:
            code = stop.code
    return code, out.getvalue(), err.getvalue()


def environment(base: Mapping[str, str] | None = None, **extra: str) -> dict[str, str]:
    """``base`` (default: this process's environment) with this checkout's ``src`` first on ``PYTHONPATH``, then
    ``extra``."""
    env = dict(os.environ if base is None else base)
    env["PYTHONPATH"] = os.pathsep.join(p for p in (SRC, env.get("PYTHONPATH")) if p)
    return {**env, **extra}


def command(
    *argv: str,
    module: str = "loopkin.cli",
    warnings_as_errors: bool = False,
    prefix: Sequence[str] = (),
    script: bool = False,
) -> list[str]:
    """``[*prefix, python, (-W error), -m, module, *argv]``, or ``[*prefix, loopkin, *argv]`` with ``script`` (the
    console script, :data:`LOOPKIN`); ``prefix`` runs it under another program (e.g. ``prlimit --fsize=65536``)."""
    if script:
        return [*prefix, LOOPKIN, *argv]
    return [*prefix, sys.executable, *(["-W", "error"] if warnings_as_errors else []), "-m", module, *argv]


def spawn(
    *argv: str,
    module: str = "loopkin.cli",
    warnings_as_errors: bool = False,
    prefix: Sequence[str] = (),
    script: bool = False,
    timeout: float = TIMEOUT,
    **kwargs: Any,
) -> subprocess.CompletedProcess[str]:
    """Run ``python -m loopkin.cli ARGV`` (or with ``script`` the ``loopkin`` console script) in a fresh process
    to the end, text output captured (unless ``stdout``/``stderr`` are given), in :func:`environment` (unless
    ``env`` is given); ``kwargs`` go to :func:`subprocess.run` (``cwd``, ``preexec_fn``, ``umask``, ...)."""
    kwargs.setdefault("stdout", subprocess.PIPE)
    kwargs.setdefault("stderr", subprocess.PIPE)
    kwargs.setdefault("env", environment())
    argv_ = command(*argv, module=module, warnings_as_errors=warnings_as_errors, prefix=prefix, script=script)
    done: subprocess.CompletedProcess[str] = subprocess.run(argv_, text=True, timeout=timeout, **kwargs)
    return done


def start(*argv: str, module: str = "loopkin.cli", **kwargs: Any) -> subprocess.Popen[str]:
    """Start ``python -m loopkin.cli ARGV`` in a fresh interpreter in the background (text mode, in
    :func:`environment` unless ``env`` is given); ``kwargs`` go to :class:`subprocess.Popen`. The caller waits
    for it (or kills it)."""
    kwargs.setdefault("env", environment())
    return subprocess.Popen(command(*argv, module=module), text=True, **kwargs)
