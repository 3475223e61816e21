"""The OpenAPI document tells the truth about the answers: schemathesis (pinned in the ``test`` extra) runs against
the real ``loopkin serve`` as a subprocess on 127.0.0.1, with a fixed seed and a bounded number of examples, and
finds nothing: no 5xx, every status, content type, header and body each operation answers is the one its schema
documents, and what the schema forbids is refused with a 4xx.

The checks are schemathesis's defaults (all of them), less one: ``positive_data_acceptance`` expects a 2xx for every
request the schema admits, which no API with rules across fields can give: a path out of the arm's reach, a joint
limit exceeded or ``base`` with ``arm: all`` is a schema-valid request that the server refuses with a documented 422
naming the field (the rules the schema cannot state are ``loopkin.api``'s, the same as the CLI's).

Two runs keep the whole under ~2 minutes on the loaded 2-core machine: the coverage phase (boundary and
schema-violating values of every field) on the operations that answer in milliseconds to a second, and examples,
fuzzing and stateful sequences on all ten. The server's CPU cap is 0.3 s per request, so that a generated
``/compare`` or ``/place`` of every arm is cut short (a documented 422) instead of running for seconds.
"""

from __future__ import annotations

import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path

import pytest

from served import Server

pytestmark = pytest.mark.skipif(not Path("/proc/net/tcp").exists(), reason="needs Linux /proc")

SCHEMATHESIS = str(Path(sys.executable).with_name("schemathesis"))
SEED = 20261222
#: The operations whose coverage phase is affordable here (measured with load average ~10: 57 s together; /compare,
#: /place and /replay added 85 s more, so they are fuzzed only).
QUICK = r"^/(health|arms|arms/\{name\}|arms/\{name\}/limits|plan|solve|fit)$"


@pytest.fixture(scope="module")
def server() -> Iterator[Server]:
    s = Server("--workers", "1", "--cpu-limit", "0.3")
    yield s
    s.stop()


#: 413 is a refusal too: a body asking for more samples than the server's cap (``fit_samples`` over the schema's
#: maximum) is answered 413 naming the field, as documented; schemathesis's default list of refusals leaves it out.
CONFIG = """[checks.negative_data_rejection]
expected-statuses = [400, 401, 403, 404, 405, 406, 409, 413, 415, 422, 428, 429]
"""


def _run(server: Server, tmp_path: Path, *options: str) -> str:
    (tmp_path / "schemathesis.toml").write_text(CONFIG)
    command = [
        SCHEMATHESIS,
        "run",
        f"http://127.0.0.1:{server.port}/openapi.json",
        "--seed",
        str(SEED),
        "--workers",
        "1",
        "--no-color",
        "--exclude-checks",
        "positive_data_acceptance",
        "--request-timeout",
        "60",
        *options,
    ]
    proc = subprocess.run(command, capture_output=True, text=True, timeout=600, cwd=tmp_path)
    output = proc.stdout + proc.stderr
    assert proc.returncode == 0, output[-20000:]
    assert "failures" not in output.split("SUMMARY")[-1].lower(), output[-20000:]
    return output


def test_schemathesis_finds_nothing_at_the_boundaries(server: Server, tmp_path: Path) -> None:
    output = _run(server, tmp_path, "--phases", "examples,coverage", "--include-path-regex", QUICK)
    assert "7 selected / 11 total" in output and "Coverage" in output, output[-3000:]
    assert server.proc.poll() is None


def test_schemathesis_finds_nothing_fuzzing_every_operation(server: Server, tmp_path: Path) -> None:
    output = _run(server, tmp_path, "--phases", "examples,fuzzing,stateful", "--max-examples", "10")
    assert "11 selected / 11 total" in output and "Fuzzing" in output, output[-3000:]
    assert server.proc.poll() is None
