"""Test helper: run the loopkin CLI in-process, with its exit status and what it printed."""

from __future__ import annotations

from typing import Any

import pytest

from loopkin.cli import main


def run(capsys: pytest.CaptureFixture[str], *argv: str) -> tuple[Any, str, str]:
    """Run the CLI in-process; argparse's own errors exit through SystemExit, ours return the status."""
    try:
        code = main(list(argv))
    except SystemExit as stop:
        code = stop.code
    out, err = capsys.readouterr()
    return code, out, err
