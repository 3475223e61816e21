"""``python -m loopkin``: the ``loopkin`` command."""

from loopkin.cli import entry

entry()
