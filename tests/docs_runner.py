"""Test helper: run the examples of a Markdown page (a docs page or README.md) as a reader would, and check what
the page says they print.

A page's fenced blocks are run in order, in one working directory per page (so a later block sees the files an
earlier one wrote; the checkout's ``examples/`` and ``urdf/`` are linked into it, as the pages' commands run from
the top of a checkout), with the venv's ``loopkin`` first on ``PATH`` and this checkout's ``src`` first on
``PYTHONPATH``:

- ``console``: every ``$ COMMAND`` line is run by bash; the lines after it, up to the next ``$`` line, are what it
  prints (standard output, then standard error), compared line by line (:func:`matches`: a ``...`` line stands
  for any lines, ``...`` in a line for any text; runs of spaces are equal). ``# exit N`` at the end of the command
  states its exit status (default 0).
- ``sh``: the whole block is one bash script (``set -euo pipefail``) that must exit 0. It runs in its own process
  group, which is killed when the script ends, so a server it started in the background (``loopkin serve &``,
  ``dask scheduler &``) does not outlive it.
- ``pycon``: a doctest (``>>>`` lines and the output they print), ``python``: code that must run; both in one
  namespace per page, in the page's directory.
- ``text``, ``toml``, ``json``, ``yaml``: not run (templates, file contents, commands for machines this one does not
  have, e.g. ``ros2``). Any other language fails, so a block cannot be skipped by a typo.

Ports: the pages use the commands' usual ports (8000 for ``loopkin serve``, 8786 for ``dask scheduler``); the
runner replaces them with free loopback ports, so runs on a shared machine do not collide.

The full demo takes ~30 s; its result (:data:`SHARED` commands) is computed once per test session and its files
copied into each page's directory that runs it again.
"""

from __future__ import annotations

import contextlib
import doctest
import os
import re
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
from dataclasses import dataclass
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"
RUN = frozenset({"console", "sh", "pycon", "python"})
SHOWN = frozenset({"text", "toml", "json", "yaml"})
#: Commands whose run is shared by every page that gives them (same text, same output, same files).
SHARED = ("loopkin demo --out loopkin-demo",)
#: Usual ports in the pages, replaced by free ones.
PORTS = ("8000", "8786")
#: Folders of the checkout the pages' commands may read (linked into each page's directory).
CHECKOUT = ("examples", "urdf")
FLAGS = doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE
TIMEOUT = 240.0  # [s] per command or block

_FENCE = re.compile(r"^```(?P<lang>[\w-]*)[^\n]*\n(?P<body>.*?)^```\s*$", flags=re.M | re.S)
_EXIT = re.compile(r"#\s*exit\s+(?P<status>\d+)\s*$")
_shared: dict[str, tuple[str, int, Path]] = {}


@dataclass(frozen=True)
class Block:
    """One fenced block: its language, its text and the line of the page it starts on (1-based)."""

    lang: str
    text: str
    line: int


def blocks(markdown: str) -> list[Block]:
    """The page's fenced blocks, in order."""
    return [Block(m["lang"], m["body"], markdown.count("\n", 0, m.start()) + 1) for m in _FENCE.finditer(markdown)]


def free_port() -> int:
    """A free TCP port on loopback."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def environment() -> dict[str, str]:
    """The environment the commands run in: the venv's scripts and this checkout's sources first."""
    env = dict(os.environ)
    env["PATH"] = f"{Path(sys.executable).parent}{os.pathsep}{env.get('PATH', '')}"
    env["PYTHONPATH"] = os.pathsep.join(p for p in (str(ROOT / "src"), env.get("PYTHONPATH")) if p)
    env["MPLBACKEND"] = "Agg"
    env.setdefault("COLUMNS", "120")
    return env


def _bash(script: str, cwd: Path, timeout: float = TIMEOUT) -> tuple[str, int]:
    """Run ``script`` with bash in its own process group; (its output, its exit status). The output goes to files,
    not pipes, so a server the script left in the background cannot hold the call open; the group is killed as
    soon as bash exits (or after ``timeout`` [s], then the status is -1)."""
    with tempfile.TemporaryFile("w+") as out, tempfile.TemporaryFile("w+") as err:
        proc = subprocess.Popen(
            ["bash", "-c", script], cwd=cwd, env=environment(), stdout=out, stderr=err, start_new_session=True
        )
        try:
            status = proc.wait(timeout=timeout)
        except subprocess.TimeoutExpired:
            status = -1
        finally:
            with contextlib.suppress(ProcessLookupError):
                os.killpg(proc.pid, signal.SIGTERM)
            proc.wait()
        out.seek(0)
        err.seek(0)
        text = out.read() + err.read()
    return (text if status != -1 else f"{text}\n[timed out after {timeout} s]"), status


def run_command(command: str, cwd: Path) -> tuple[str, int]:
    """Run one ``$`` command of a page with bash in ``cwd``: (what it printed, stdout then stderr; its exit status).
    A :data:`SHARED` command runs once per session and its files are copied into ``cwd``."""
    if command not in SHARED:
        return _bash(command, cwd)
    if command not in _shared:
        home = Path(tempfile.mkdtemp(prefix="loopkin-docs-shared-"))
        output, status = _bash(command, home)
        _shared[command] = (output, status, home)
    output, status, home = _shared[command]
    for entry in home.iterdir():
        target = cwd / entry.name
        if entry.is_dir():
            shutil.copytree(entry, target, dirs_exist_ok=True)
        else:
            shutil.copy2(entry, target)
    return output, status


@dataclass(frozen=True)
class Failure:
    """One example that did not do what its page says."""

    page: str
    line: int
    what: str

    def __str__(self) -> str:
        return f"{self.page}:{self.line}: {self.what}"


def _line_pattern(line: str) -> str:
    parts = [r"[ \t]+".join(re.escape(word) for word in piece.split()) for piece in line.strip().split("...")]
    return r"[ \t]*" + ".*".join(parts) + r"[ \t]*\n"


def matches(want: str, got: str) -> bool:
    """Whether ``got`` is what ``want`` says, line by line: a line ``...`` stands for any number of lines, ``...``
    inside a line for any text on that line; runs of spaces match any run of spaces; blank lines are ignored."""
    pattern = "".join(
        r"(?:.*\n)*?" if line.strip() == "..." else _line_pattern(line) for line in want.splitlines() if line.strip()
    )
    text = "".join(f"{line}\n" for line in got.splitlines() if line.strip())
    return re.fullmatch(pattern, text) is not None


@dataclass(frozen=True)
class Example:
    """One ``$`` command of a console block: the page's line it is on (1-based), the command, what the page shows
    it prints (``want``, for :func:`matches`; empty: not checked) and the exit status the page gives it."""

    line: int
    command: str
    want: str
    status: int


def console_examples(block: Block) -> list[Example]:
    """The ``$`` commands of a console block, each with the lines after it up to the next ``$`` line."""
    lines = block.text.splitlines()
    starts = [i for i, line in enumerate(lines) if line.startswith("$ ")]
    examples = []
    for k, i in enumerate(starts):
        command = lines[i][2:]
        end = starts[k + 1] if k + 1 < len(starts) else len(lines)
        match = _EXIT.search(command)
        want = "\n".join(lines[i + 1 : end]).rstrip() + "\n"
        examples.append(Example(block.line + 1 + i, command, want, int(match["status"]) if match else 0))
    return examples


def _console(block: Block, cwd: Path, page: str) -> list[Failure]:
    failures = []
    examples = console_examples(block)
    if not examples:
        return [Failure(page, block.line, "a console block without a `$ ` command")]
    for example in examples:
        command, want, expected, line = example.command, example.want, example.status, example.line
        got, status = run_command(command, cwd)
        if status != expected:
            failures.append(Failure(page, line, f"`{command}` exited {status}, the page says {expected}:\n{got}"))
        elif want.strip() and not matches(want, got):
            failures.append(Failure(page, line, f"`{command}` printed\n{got}\nthe page says\n{want}"))
    return failures


def run_page(path: Path, workdir: Path, namespace: dict[str, Any] | None = None) -> list[Failure]:
    """Run every example of the page at ``path`` in ``workdir``; the failures (empty: all did as the page says)."""
    text = path.read_text(encoding="utf-8")
    for port in PORTS:
        text = re.sub(rf"\b{port}\b", str(free_port()), text)
    page = str(path.relative_to(ROOT))
    for name in CHECKOUT:  # the pages' commands run as from the top of a checkout
        if not (workdir / name).exists():
            (workdir / name).symlink_to(ROOT / name, target_is_directory=True)
    namespace = {"__name__": "__docs__"} if namespace is None else namespace
    failures: list[Failure] = []
    here, saved = Path.cwd(), dict(os.environ)
    os.chdir(workdir)
    os.environ.update(environment())  # python blocks start `loopkin` as the shell would
    try:
        for block in blocks(text):
            if block.lang in SHOWN:
                continue
            if block.lang not in RUN:
                failures.append(Failure(page, block.line, f"a ```{block.lang} block: not run and not shown-only"))
            elif block.lang == "console":
                failures += _console(block, workdir, page)
            elif block.lang == "sh":
                got, status = _bash("set -euo pipefail\n" + block.text, workdir)
                if status != 0:
                    failures.append(Failure(page, block.line, f"the sh block exited {status}:\n{got[-3000:]}"))
            elif block.lang == "python":
                try:
                    exec(compile(block.text, f"{page}:{block.line}", "exec"), namespace)
                except Exception as exc:
                    failures.append(Failure(page, block.line, f"the python block raised {exc!r}"))
            else:
                test = doctest.DocTestParser().get_doctest(block.text, namespace, page, page, block.line)
                report: list[str] = []
                runner = doctest.DocTestRunner(optionflags=FLAGS)
                runner.run(test, out=report.append, clear_globs=False)
                if runner.failures:
                    failures.append(Failure(page, block.line, "".join(report)))
    finally:
        os.chdir(here)
        os.environ.clear()
        os.environ.update(saved)
    return failures


def pages() -> list[Path]:
    """Every Markdown page of the site (the generated references have no examples of their own)."""
    return sorted(p for p in DOCS.rglob("*.md") if "hooks" not in p.parts)
