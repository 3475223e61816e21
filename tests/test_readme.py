"""The README runs as written and prints what it says: every `loopkin` command of its quick start and every line
of its Python quick start, checked against the output it shows (tests/docs_runner.py); it stays short, cites the
paper, and its links into the documentation resolve.
"""

import re
from pathlib import Path

import pytest

from docs_runner import blocks, run_page

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / "README.md"
TEXT = README.read_text(encoding="utf-8")
BLOCKS = blocks(TEXT)
COMMANDS = [line[2:] for b in BLOCKS if b.lang == "console" for line in b.text.splitlines() if line.startswith("$ ")]
PYTHON = [b for b in BLOCKS if b.lang == "pycon"]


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


def test_every_readme_example_prints_what_the_readme_says(tmp_path: Path) -> None:
    """Runs the quick start's commands in a fresh folder (their output and exit status against what the README
    shows) and the Python quick start as a doctest."""
    failures = run_page(README, tmp_path)
    assert not failures, "\n\n".join(map(str, failures))
    assert (tmp_path / "replay.html").stat().st_size > 100_000  # three.js inlined: the page works offline
    assert (tmp_path / "loopkin-demo" / "index.html").is_file()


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
