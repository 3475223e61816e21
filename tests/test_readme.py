"""The README runs as written and prints what it says: every `loopkin` command of its quick start and every line
of its Python quick start, each checked against the output the README shows it printing (one test per command);
a README that drifts from the program fails, which a second set of tests proves by changing each shown number in
turn (the comparison must then fail). It stays short, cites the paper, and its links into the documentation
resolve.

How printed and shown output are compared (tests/docs_runner.py's ``matches`` for the commands, doctest with
ELLIPSIS and NORMALIZE_WHITESPACE for the Python): runs of spaces are equal and blank lines are ignored; a ``...``
line stands for any lines and ``...`` in a line for any text, where the README shows them (the machine-dependent
round-off columns of ``solve``, the rows after the paper's three arms in ``fit``, the demo's progress lines);
everything else, every number included, is compared as text, exactly as printed (no tolerance: the commands
round to 6-7 significant digits and print no timings).
"""

import doctest
import re
from dataclasses import dataclass, field
from pathlib import Path

import pytest

import docs_runner
from docs_runner import Example, blocks, console_examples, matches, run_command

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / "README.md"
TEXT = README.read_text(encoding="utf-8")
BLOCKS = blocks(TEXT)
EXAMPLES = [e for b in BLOCKS if b.lang == "console" for e in console_examples(b)]
COMMANDS = [e.command for e in EXAMPLES]
PYTHON = [b for b in BLOCKS if b.lang == "pycon"]
#: A number as the README shows it (a coordinate, a table cell, a count, 1.0e-12, 2.65844e+06), not a digit inside
#: a name (O1, theta3, lambda2).
NUMBER = re.compile(r"(?<![\w.^])-?\d+(?:\.\d+)?(?:e[+-]?\d+)?(?![\w.])")


def test_the_readme_is_short_and_has_its_parts() -> None:
    assert len(TEXT.splitlines()) <= 200
    headings = re.findall(r"^## (.+)$", TEXT, flags=re.M)
    assert headings[:4] == ["Install", "Quick start", "Python quick start", "Documentation"]
    assert TEXT.count("![") == 1, "one picture"
    assert "make demo" in TEXT and "make test" in TEXT


def test_the_quick_start_has_commands_and_code() -> None:
    """Five quick-start commands and the Python quick start (the docs pages hold the other recipes, each run by
    tests/test_docs.py); every shown block is either run or plainly not a command (the two make commands)."""
    assert len(COMMANDS) >= 5 and all(c.startswith("loopkin ") for c in COMMANDS)
    assert {c.split()[1] for c in COMMANDS} >= {"plan", "solve", "fit", "replay", "demo"}
    assert PYTHON and PYTHON[0].text.count(">>> ") >= 10
    shown = [b for b in BLOCKS if b.lang not in ("console", "pycon")]
    assert all(b.lang == "text" for b in shown)
    assert all(
        line.startswith(("make ", "python3 -m venv", "pip install")) for b in shown for line in b.text.splitlines()
    )


@dataclass(frozen=True)
class Ran:
    """What running the README's examples printed: each command's output and exit status, in the folder they ran
    in; each doctest example's (shown, printed) pair."""

    folder: Path
    commands: dict[str, tuple[str, int]] = field(repr=False)
    python: list[tuple[str, str]] = field(repr=False)
    python_failures: int
    python_report: str = field(repr=False)


class _Recorder(doctest.OutputChecker):
    """doctest's own comparison, recording every (shown, printed) pair it is asked about."""

    def __init__(self) -> None:
        self.seen: list[tuple[str, str]] = []

    def check_output(self, want: str, got: str, optionflags: int) -> bool:
        self.seen.append((want, got))
        return super().check_output(want, got, optionflags)


@pytest.fixture(scope="module")
def ran(tmp_path_factory: pytest.TempPathFactory) -> Ran:
    """The quick start's commands run in order in one fresh folder (as from the top of a checkout: its examples/
    and urdf/ linked in), then the Python quick start as one doctest."""
    folder = tmp_path_factory.mktemp("readme")
    for name in docs_runner.CHECKOUT:
        (folder / name).symlink_to(ROOT / name, target_is_directory=True)
    commands = {e.command: run_command(e.command, folder) for e in EXAMPLES}
    (block,) = PYTHON
    test = doctest.DocTestParser().get_doctest(block.text, {"__name__": "__docs__"}, "README", "README", block.line)
    recorder = _Recorder()
    report: list[str] = []
    runner = doctest.DocTestRunner(checker=recorder, optionflags=docs_runner.FLAGS)
    runner.run(test, out=report.append)
    return Ran(folder, commands, recorder.seen, runner.failures, "".join(report))


def _changed(shown: str, number: re.Match[str]) -> str:
    """``shown`` with the last digit of one shown number changed (d -> d + 1 mod 10)."""
    end = number.end() - 1
    while not shown[end].isdigit():
        end -= 1
    return shown[:end] + str((int(shown[end]) + 1) % 10) + shown[end + 1 :]


@pytest.mark.parametrize("example", EXAMPLES, ids=COMMANDS)
def test_each_command_prints_what_the_readme_shows(ran: Ran, example: Example) -> None:
    got, status = ran.commands[example.command]
    assert status == example.status, f"README.md:{example.line}: `{example.command}` exited {status}:\n{got}"
    assert matches(example.want, got), f"README.md:{example.line}: printed\n{got}\nthe README shows\n{example.want}"
    if example.command.startswith("loopkin replay --html "):
        assert (ran.folder / "replay.html").stat().st_size > 100_000  # three.js inlined: the page works offline
    if example.command.startswith("loopkin demo --out "):
        assert (ran.folder / "loopkin-demo" / "index.html").is_file()


def test_the_python_quick_start_prints_what_the_readme_shows(ran: Ran) -> None:
    assert ran.python_failures == 0, ran.python_report
    (block,) = PYTHON
    assert len(ran.python) == len(doctest.DocTestParser().get_examples(block.text))  # every example compared (13)


SHOWN_NUMBERS = [e for e in EXAMPLES if NUMBER.search(e.want)]


@pytest.mark.parametrize("example", SHOWN_NUMBERS, ids=[e.command for e in SHOWN_NUMBERS])
def test_a_changed_number_in_a_command_output_fails(ran: Ran, example: Example) -> None:
    """The README with any one shown number changed (its last digit) no longer matches what the command printed:
    no number is hidden from the comparison by a wildcard or the whitespace rule."""
    got, _ = ran.commands[example.command]
    assert matches(example.want, got)  # as shown, it matches: a failed run cannot pass this test
    numbers = list(NUMBER.finditer(example.want))
    assert numbers
    unnoticed = [n.group() for n in numbers if matches(_changed(example.want, n), got)]
    assert not unnoticed, f"README.md:{example.line}: changing these shown numbers goes unnoticed: {unnoticed}"


def test_a_changed_number_in_the_python_output_fails(ran: Ran) -> None:
    """The same for every number the Python quick start shows (doctest's own comparison, same flags)."""
    checker = doctest.OutputChecker()
    changed = 0
    for want, got in ran.python:
        assert checker.check_output(want, got, docs_runner.FLAGS), (want, got)  # as shown, it matches
        for number in NUMBER.finditer(want):
            assert not checker.check_output(_changed(want, number), got, docs_runner.FLAGS), (want, number.group())
            changed += 1
    assert changed > 0  # 14 shown numbers in the README today (shapes, rounded values, the check count)


@pytest.mark.parametrize("target", sorted(set(re.findall(r"\]\(((?:docs|benchmarks|examples)/[^)#]*)", TEXT))))
def test_readme_links_resolve(target: str) -> None:
    assert (ROOT / target).exists(), target


def test_readme_cites_the_paper_correctly() -> None:
    assert "Marek Boryga" in TEXT and "Kołodziej" not in TEXT
    assert "60 (2014) 12, 804–814" in TEXT and "10.5545/sv-jme.2014.1965" in TEXT


def test_the_exit_code_table_is_the_cli_rule() -> None:
    """The table in the docs (reference/files.md, moved from the README) is the CLI's rule."""
    from loopkin.cli import common

    text = (ROOT / "docs" / "reference" / "files.md").read_text(encoding="utf-8")
    table = text[text.index("## Exit codes") :].split("\n\n")[1]
    statuses = [int(line.split("|")[1]) for line in table.splitlines()[2:]]
    assert statuses == [common.EXIT_OK, common.EXIT_FAILED, common.EXIT_USAGE, common.EXIT_INTERRUPTED]
    assert "limit" in table.splitlines()[3] and "bad input" in table.splitlines()[4]


def test_packaging_truths() -> None:
    """The license pyproject declares is the LICENSE file; CI runs the linters before the tests; the test extra
    holds the docs extra and the notebook runner, pinned."""
    import tomllib

    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    assert project["license"] == "BSD-3-Clause"
    assert (ROOT / "LICENSE").read_text().startswith("BSD 3-Clause License")
    steps = [line.strip() for line in (ROOT / ".ci" / "run").read_text().splitlines() if line.startswith("make")]
    assert steps == ["make lint", "make test"]
    extras = project["optional-dependencies"]
    assert {"mkdocs==1.6.1", "mkdocs-material==9.8.1", "mkdocstrings==1.0.8", "mkdocstrings-python==2.0.11"} <= set(
        extras["docs"]
    )
    test = " ".join(extras["test"])
    assert "docs" in test and "nbclient==0.11.0" in test and "nbmake==1.5.5" in test and "ipykernel==7.4.0" in test
