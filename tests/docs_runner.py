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

The full demo takes ~30 s; its result (:data:`SHARED` commands) is computed once per test session (in a folder
that every process of the session shares, under a lock) and its files copied into each page's directory that runs
it again.

Speed (tests/test_docs.py took ~5.5 min): most of it is the examples' own work (the Panda's jerk-limited law, the
study sweeps, the service), and ~0.6 s of CPU per command is Python importing loopkin, Pinocchio, NumPy, SciPy and
Matplotlib. So a console line that is a plain ``loopkin ARGS`` (no quotes, pipes, redirections, variables or globs:
:data:`PLAIN`) runs in a fork of a Python that has already imported them (:data:`_SERVER`): the same program, argv,
environment and directory as from bash, stdout and stderr to files, its own process group (killed when it ends or
after ``timeout``), the exit status as bash gives it; anything else runs in bash. Pages are independent (each its
own directory, namespace and ports), so :func:`run_pages` runs several at once in a pool of processes, the slowest
first (:data:`SLOW`).
"""

from __future__ import annotations

import atexit
import concurrent.futures
import contextlib
import doctest
import fcntl
import hashlib
import json
import multiprocessing
import os
import re
import shlex
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
from collections.abc import Sequence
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

#: The environment variable naming the folder of the :data:`SHARED` runs (made once, inherited by the pool).
SHARED_FOLDER = "LOOPKIN_DOCS_SHARED"
#: The pages that take longest (measured: 80–140 s and 46–84 s of a ~5 min run under load), started first so that
#: no slow page is left running alone at the end.
SLOW = ("howto/paper-corner.md", "howto/study.md", "howto/service.md", "getting-started.md", "howto/polyline.md")
#: Pages run at once by :func:`run_pages` (the machine's two cores).
WORKERS = 2

#: A console line run in a fork of the preloaded Python: ``loopkin`` and plain words (a ``# exit N`` comment after).
PLAIN = re.compile(r"^loopkin(?P<args>(?: [^|;&<>$`()\\*?\"'#~{}\[\]!]*)?)(?:#\s*exit\s+\d+)?\s*$")
#: Subcommands that keep running (servers): always from bash.
NOT_FORKED = frozenset({"serve"})
#: The preloaded Python: reads one job a line (JSON: argv, cwd, out, err, timeout) and answers its exit status.
_SERVER = """
import json, os, signal, sys, time
import loopkin.api, loopkin.cli, matplotlib.pyplot, numpy, pinocchio, scipy.optimize  # what every command imports
from loopkin.cli import entry

for line in sys.stdin:
    job = json.loads(line)
    pid = os.fork()
    if pid == 0:  # the command: its own process group, directory, streams and argv; exits as the console script does
        os.setpgid(0, 0)
        os.chdir(job["cwd"])
        for fd, path, flags in ((0, os.devnull, os.O_RDONLY), (1, job["out"], os.O_WRONLY | os.O_TRUNC),
                                (2, job["err"], os.O_WRONLY | os.O_TRUNC)):
            opened = os.open(path, flags)
            os.dup2(opened, fd)
            os.close(opened)
        sys.stdin = open(os.devnull)
        sys.argv = job["argv"]
        entry()
        sys.exit(0)
    deadline = time.monotonic() + job["timeout"]
    while not (done := os.waitpid(pid, os.WNOHANG))[0] and time.monotonic() < deadline:
        time.sleep(0.01)
    if not done[0]:
        os.killpg(pid, signal.SIGKILL)
        done = os.waitpid(pid, 0)
        code = -1
    else:
        code = os.waitstatus_to_exitcode(done[1])
        code = 128 - code if code < 0 else code  # killed by signal N: bash says 128 + N
    try:
        os.killpg(pid, signal.SIGTERM)  # what it left running, as bash's process group is
    except ProcessLookupError:
        pass
    print(json.dumps({"status": code}), flush=True)
"""
_server: list[subprocess.Popen[str]] = []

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


def _shared_folder() -> Path:
    """The folder of the :data:`SHARED` runs of this session (made on first use and put in the environment, so that
    the processes of :func:`run_pages` share it)."""
    folder = os.environ.get(SHARED_FOLDER)
    if not folder:
        folder = tempfile.mkdtemp(prefix="loopkin-docs-shared-")
        os.environ[SHARED_FOLDER] = folder
    return Path(folder)


def _forked(argv: list[str], cwd: Path, timeout: float = TIMEOUT) -> tuple[str, int]:
    """Run ``loopkin ARGV`` in a fork of the preloaded Python (:data:`_SERVER`, started on first use, one per
    process); (its output, its exit status) as :func:`_bash` gives them."""
    if not _server or _server[0].poll() is not None:
        _server[:] = [
            subprocess.Popen(
                [sys.executable, "-c", _SERVER],
                stdin=subprocess.PIPE,
                stdout=subprocess.PIPE,
                env=environment(),
                cwd=ROOT,
                text=True,
            )
        ]
        atexit.register(_stop_server, _server[0])
    server = _server[0]
    assert server.stdin is not None and server.stdout is not None
    with tempfile.NamedTemporaryFile("w+") as out, tempfile.NamedTemporaryFile("w+") as err:
        program = str(Path(sys.executable).with_name("loopkin"))
        job = {"argv": [program, *argv], "cwd": str(cwd), "out": out.name, "err": err.name, "timeout": timeout}
        server.stdin.write(json.dumps(job) + "\n")
        server.stdin.flush()
        answer = json.loads(server.stdout.readline())
        text = out.read() + err.read()
    status = int(answer["status"])
    return (text if status != -1 else f"{text}\n[timed out after {timeout} s]"), status


def _stop_server(server: subprocess.Popen[str]) -> None:
    """End the preloaded Python (its input closed, it leaves its loop) and wait for it: nothing is left running."""
    with contextlib.suppress(OSError, ValueError):
        if server.stdin is not None:
            server.stdin.close()
    try:
        server.wait(timeout=10)
    except subprocess.TimeoutExpired:
        server.kill()
        server.wait()


def _run(command: str, cwd: Path) -> tuple[str, int]:
    """A console line: in a fork of the preloaded Python if it is a plain ``loopkin`` command, else in bash."""
    plain = PLAIN.match(command)
    argv = shlex.split(plain["args"]) if plain else []
    if plain and argv and argv[0] not in NOT_FORKED:
        return _forked(argv, cwd)
    return _bash(command, cwd)


def run_command(command: str, cwd: Path) -> tuple[str, int]:
    """Run one ``$`` command of a page in ``cwd`` (:func:`_run`: bash, or a fork of the preloaded Python for a plain
    ``loopkin`` line): (what it printed, stdout then stderr; its exit status). A :data:`SHARED` command runs once per
    session (across the processes of :func:`run_pages`) and its files are copied into ``cwd``."""
    if command not in SHARED:
        return _run(command, cwd)
    if command not in _shared:
        folder = _shared_folder()
        key = hashlib.sha256(command.encode()).hexdigest()[:16]
        home, result = folder / key, folder / f"{key}.json"
        with open(folder / f"{key}.lock", "w") as lock:  # the first process runs it, the others wait and read it
            fcntl.flock(lock, fcntl.LOCK_EX)
            if not result.exists():
                home.mkdir()
                output, status = _run(command, home)
                result.write_text(json.dumps({"output": output, "status": status}), encoding="utf-8")
        done = json.loads(result.read_text(encoding="utf-8"))
        _shared[command] = (done["output"], done["status"], home)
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
    _shared_folder()  # before the environment is saved: the folder stays named after the page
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


def run_pages(jobs: Sequence[tuple[Path, Path]], workers: int = WORKERS) -> list[list[Failure] | BaseException]:
    """:func:`run_page` for each (page, working directory) of ``jobs``, ``workers`` pages at once, each in a process
    of its own (a page changes the process's directory and environment while it runs; fresh interpreters, as the
    test process may hold threads); the :data:`SLOW` pages are started first. In ``jobs``' order: each page's
    failures, or the exception that stopped it."""
    _shared_folder()  # named in the environment before the pool starts, so its processes share the SHARED runs
    order = sorted(range(len(jobs)), key=lambda i: _slowness(jobs[i][0]))
    context = multiprocessing.get_context("spawn")
    results: list[list[Failure] | BaseException] = [[] for _ in jobs]
    with concurrent.futures.ProcessPoolExecutor(max_workers=workers, mp_context=context) as pool:
        futures = {pool.submit(run_page, *jobs[i]): i for i in order}
        for future in concurrent.futures.as_completed(futures):
            error = future.exception()
            results[futures[future]] = future.result() if error is None else error
    return results


def _slowness(path: Path) -> int:
    name = path.relative_to(DOCS).as_posix() if path.is_relative_to(DOCS) else path.name
    return SLOW.index(name) if name in SLOW else len(SLOW)
