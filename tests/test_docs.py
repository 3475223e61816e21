"""The documentation site: it builds offline and strict, its references are generated from the code, it opens in
headless Chromium without an error or a request that leaves the machine, and every example on every page runs and
prints what the page says (tests/docs_runner.py).
"""

from __future__ import annotations

import argparse
import os
import re
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path

import pytest
import yaml

from docs_runner import DOCS, ROOT, Block, Failure, blocks, environment, free_port, matches, pages, run_page, run_pages
from paper_corner import B, M

MKDOCS = [sys.executable, "-m", "mkdocs"]


def _build(config: Path, site: Path) -> subprocess.CompletedProcess[str]:
    env = environment() | {"NO_MKDOCS_2_WARNING": "1"}
    return subprocess.run(
        [*MKDOCS, "build", "--strict", "--config-file", str(config), "--site-dir", str(site)],
        cwd=ROOT,
        env=env,
        capture_output=True,
        text=True,
        timeout=600,
    )


@pytest.fixture(scope="module")
def site(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The site, built as `make docs` builds it (strict: any warning fails), into a temporary folder."""
    out = tmp_path_factory.mktemp("site")
    done = _build(ROOT / "mkdocs.yml", out)
    assert done.returncode == 0, done.stderr[-4000:]
    return out


def _config() -> dict[str, object]:
    # mkdocs.yml holds no Python tags, so plain YAML reads it.
    loaded: dict[str, object] = yaml.safe_load((ROOT / "mkdocs.yml").read_text(encoding="utf-8"))
    return loaded


def test_the_build_is_offline_and_strict() -> None:
    """Strict, no Google fonts, every link check of MkDocs 1.6 at warning level (strict turns each into a failure),
    and `make docs` builds it strict."""
    config = _config()
    assert config["strict"] is True
    theme = config["theme"]
    assert isinstance(theme, dict) and theme["name"] == "material" and theme["font"] is False
    validation = config["validation"]
    assert isinstance(validation, dict)
    assert validation["links"] == {
        "not_found": "warn",
        "anchors": "warn",
        "absolute_links": "warn",
        "unrecognized_links": "warn",
    }
    assert validation["nav"]["not_found"] == "warn" and validation["anchors"] == "warn"
    makefile = (ROOT / "Makefile").read_text()
    assert re.search(r"^docs:.*\n(\t.*\n)*\t.*mkdocs build --strict", makefile, flags=re.M)


@pytest.mark.parametrize(
    ("page", "problem"),
    [("[a missing anchor](other.md#no-such-heading)", "anchor"), ("[a missing page](missing.md)", "missing.md")],
)
def test_a_broken_link_fails_the_build(tmp_path: Path, page: str, problem: str) -> None:
    """The same validation settings on a two-page site: a link to a heading or a page that is not there fails."""
    docs = tmp_path / "docs"
    docs.mkdir()
    (docs / "index.md").write_text(f"# Home\n\n{page}\n")
    (docs / "other.md").write_text("# Other\n\n## A heading\n")
    config = {
        "site_name": "t",
        "docs_dir": str(docs),
        "strict": True,
        "validation": _config()["validation"],
        "theme": {"name": "material", "font": False},
    }
    (tmp_path / "mkdocs.yml").write_text(yaml.safe_dump(config))
    done = _build(tmp_path / "mkdocs.yml", tmp_path / "site")
    assert done.returncode != 0 and problem in done.stderr, done.stderr


def _options(parser: argparse.ArgumentParser, name: str) -> Iterator[tuple[str, str]]:
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for sub_name, sub in action.choices.items():
                yield from _options(sub, f"{name} {sub_name}")
        else:
            for option in action.option_strings:
                yield name, option


def test_the_cli_reference_is_the_parser(site: Path) -> None:
    """Every subcommand gets a section and every one of its options a row, from loopkin.cli.build_parser."""
    from loopkin.cli import build_parser

    html = (site / "reference" / "cli.html").read_text(encoding="utf-8")
    sections = re.split(r"<h2 id=\"", html)
    found = {}
    for section in sections[1:]:
        title = re.search(r">(loopkin[^<]*)<", section)
        if title:
            found[title[1].strip()] = section
    listed = list(_options(build_parser(), "loopkin"))
    commands = {name for name, _ in listed if name != "loopkin"}
    assert commands <= set(found) and len(commands) >= 12
    missing = [
        (name, option) for name, option in listed if name != "loopkin" and f"<code>{option}</code>" not in found[name]
    ]
    assert not missing


def test_the_http_reference_is_the_openapi_schema(site: Path) -> None:
    from loopkin.service.app import create_app

    spec = create_app().openapi()
    html = (site / "reference" / "http.html").read_text(encoding="utf-8")
    for path, methods in spec["paths"].items():
        for method in methods:
            assert f"{method.upper()} {path}" in html
    body = spec["components"]["schemas"]["SolveBody"]["properties"]
    assert all(f"<code>{field}</code>" in html for field in body)


def test_the_python_reference_has_real_docstrings(site: Path) -> None:
    """mkdocstrings rendered the numpy sections of the public API's docstrings (parameters, returns, raises)."""
    html = (site / "reference" / "python.html").read_text(encoding="utf-8")
    for name in ("plan_loop", "solve_arm", "load_arm", "fit", "plan_polyline", "load_urdf_arm"):
        assert 'id="loopkin.' in html and name in html
    for section in ("Parameters:", "Returns:", "Raises:", "Examples:"):
        assert html.count(section) >= 4, section


def test_the_site_opens_in_chromium_without_errors(site: Path, tmp_path: Path) -> None:
    """Every page over HTTP on loopback in headless Chromium: no console error or uncaught exception, every
    resource it loaded from this server (nothing from a CDN), none missing (the server answered no 404)."""
    from browser import DevTools

    port = free_port()
    log_file = (tmp_path / "http.log").open("w")
    server = subprocess.Popen(
        [sys.executable, "-m", "http.server", str(port), "--bind", "127.0.0.1", "--directory", str(site)],
        stdout=log_file,
        stderr=subprocess.STDOUT,
        start_new_session=True,
    )
    origin = f"http://127.0.0.1:{port}"
    html_pages = sorted(p.relative_to(site).as_posix() for p in site.rglob("*.html") if p.name != "404.html")
    try:
        import urllib.request

        for _ in range(100):
            try:
                urllib.request.urlopen(origin, timeout=1).close()
                break
            except OSError:
                import time

                time.sleep(0.1)
        with DevTools(f"{origin}/index.html") as chromium:
            chromium.wait_for("document.readyState === 'complete'", 30, "the home page loaded")
            for page in html_pages:
                chromium._call("Page.navigate", session=True, url=f"{origin}/{page}")  # the helper's CDP call
                chromium.wait_for(
                    f"location.href.endsWith({page!r}) && document.readyState === 'complete'", 30, f"{page} loaded"
                )
                chromium.frames(2)
                resources = chromium.evaluate("performance.getEntriesByType('resource').map(e => e.name)")
                assert isinstance(resources, list) and resources, page
                foreign = [r for r in resources if not str(r).startswith(origin)]
                assert not foreign, (page, foreign)
                assert chromium.evaluate("document.querySelector('h1') !== null"), page
            assert not chromium.errors, chromium.errors
    finally:
        server.terminate()
        server.wait(timeout=10)
        log_file.close()
    log = (tmp_path / "http.log").read_text()
    assert len(html_pages) >= 20
    assert '" 404 ' not in log, [line for line in log.splitlines() if '" 404 ' in line]


# ---------------------------------------------------------------------------------------------------------------
# The examples of every page.

PAGES = pages()


def test_every_how_to_page_has_examples_that_run() -> None:
    for page in (DOCS / "howto").glob("*.md"):
        runnable = [
            b for b in blocks(page.read_text(encoding="utf-8")) if b.lang in {"console", "sh", "python", "pycon"}
        ]
        assert runnable, f"{page.name} has no example the tests run"


#: Page → its failures, or the exception that stopped it.
Runs = dict[Path, list[Failure] | BaseException]


@pytest.fixture(scope="module")
def page_runs(request: pytest.FixtureRequest, tmp_path_factory: pytest.TempPathFactory) -> Runs:
    """Every page this session's tests ask for, run at once in a pool (docs_runner.run_pages), each in a directory of
    its own."""
    wanted = [
        item.callspec.params["page"]
        for item in request.session.items
        if getattr(item, "originalname", None) == "test_page_examples_print_what_the_page_says"
    ]
    jobs = [(page, tmp_path_factory.mktemp(page.stem)) for page in wanted]
    return dict(zip(wanted, run_pages(jobs), strict=True))


@pytest.mark.parametrize("page", PAGES, ids=[p.relative_to(DOCS).as_posix() for p in PAGES])
def test_page_examples_print_what_the_page_says(page: Path, page_runs: Runs) -> None:
    failures = page_runs[page]
    if isinstance(failures, BaseException):
        raise failures
    assert not failures, "\n\n".join(map(str, failures))


def test_the_runner_catches_what_is_wrong(tmp_path: Path) -> None:
    """A page whose examples are wrong in each way the runner checks: each is reported, the right one passes."""
    page = tmp_path / "page.md"
    page.write_text(
        "```console\n$ echo 1; echo 2\n1\n2\n$ echo 1; echo 2\n1\n3\n$ exit 1  # exit 1\n$ exit 3  # exit 1\n```\n\n"
        "```sh\ntrue\nfalse\ntrue\n```\n\n```pycon\n>>> 1 + 1\n3\n```\n\n```python\nassert 1 == 2\n```\n\n"
        "```bash\nls\n```\n"
    )
    import docs_runner

    here = docs_runner.ROOT
    try:
        docs_runner.ROOT = tmp_path  # the page's name is given relative to ROOT
        for name in ("examples", "urdf", "work"):
            (tmp_path / name).mkdir()
        failures = run_page(page, tmp_path / "work")
    finally:
        docs_runner.ROOT = here
    lines = sorted(f.line for f in failures)
    assert lines == [5, 9, 12, 18, 23, 27], "\n".join(map(str, failures))


def test_a_plain_command_runs_forked_as_from_bash(tmp_path: Path) -> None:
    """A plain ``loopkin`` line gives from the preloaded fork what it gives from bash: output, exit status and the
    files it writes; a line with shell syntax goes to bash; a command past its timeout is stopped (status -1)."""
    import docs_runner

    straight = ",".join(f"{2 * m - b:g}" for b, m in zip(B, M, strict=True))  # E on the line B→M: no corner
    for k, command in enumerate(("loopkin plan --csv plan.csv", f"loopkin plan --E {straight}  # exit 2")):
        forked, bashed = tmp_path / f"forked{k}", tmp_path / f"bash{k}"
        forked.mkdir()
        bashed.mkdir()
        assert docs_runner.PLAIN.match(command), command
        assert docs_runner._run(command, forked) == docs_runner._bash(command, bashed), command
        assert {p.name: p.read_bytes() for p in forked.iterdir()} == {p.name: p.read_bytes() for p in bashed.iterdir()}
    for shell in (
        "loopkin plan | head -2",
        'loopkin plan --waypoints "0,0,0;1,0,0;1,1,0"',
        "loopkin plan > x",
        "X=1 loopkin plan",
        "loopkin plan $HOME",
    ):
        assert not docs_runner.PLAIN.match(shell), shell
    text, status = docs_runner._forked(["arms"], tmp_path, timeout=0.2)  # `loopkin arms` loads every arm: seconds
    assert status == -1 and text.endswith("[timed out after 0.2 s]"), (status, text[-200:])


def test_matching_by_lines() -> None:
    got = "arm  v_max\nscara  0.7743149  theta1\ncartesian  1  lambda2\n"
    assert matches("arm v_max\n...\n", got)
    assert matches("...\ncartesian  1  lambda2\n", got)
    assert matches("arm  v_max\nscara  0.77...  theta1\n...\n", got)
    assert not matches("arm  v_max\nscara  0.7743148  theta1\n...\n", got)  # one digit
    assert not matches("arm  v_max\n", got)  # the rest of the output is not shown and no `...` says so
    assert not matches("...\nscara\n...\n", got)  # a line matches whole, not a prefix


def test_blocks_are_found_with_their_lines() -> None:
    text = "# t\n\n```sh\nls\n```\n\ntext\n```console\n$ pwd\n```\n"
    assert blocks(text) == [Block("sh", "ls\n", 3), Block("console", "$ pwd\n", 8)]


def test_the_pages_run_in_this_checkout() -> None:
    assert environment()["PYTHONPATH"].split(os.pathsep)[0] == str(ROOT / "src")


def _public_api() -> list[object]:
    import loopkin
    from loopkin.arms.urdf import load_urdf_arm
    from loopkin.feasibility import fit
    from loopkin.paths.polyline import plan_polyline
    from loopkin.pipeline import solve_arm
    from loopkin.robots import load_arm

    return [loopkin.plan_loop, loopkin.corner_geometry, plan_polyline, load_arm, load_urdf_arm, solve_arm, fit]


def test_the_public_api_docstrings_are_numpy_style_and_their_examples_run(monkeypatch: pytest.MonkeyPatch) -> None:
    """Each public function's docstring has the numpy sections, and its example gives what it shows (doctest,
    from the top of the checkout, as the examples' paths are written)."""
    import doctest

    monkeypatch.chdir(ROOT)
    for function in _public_api():
        text = function.__doc__ or ""
        for section in (
            "Parameters\n    ----------",
            "Returns\n    -------",
            "Raises\n    ------",
            "Examples\n    --------",
        ):
            assert section in text, (function, section)
        finder = doctest.DocTestFinder(recurse=False)
        runner = doctest.DocTestRunner(optionflags=doctest.ELLIPSIS)
        report: list[str] = []
        for test in finder.find(function, globs={}):
            assert test.examples, function
            runner.run(test, out=report.append)
        assert runner.failures == 0 and runner.tries >= 2, "".join(report)
