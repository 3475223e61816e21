"""``python -m loopkin.cli``."""

from loopkin.cli import entry

entry()
