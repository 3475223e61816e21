"""``python -m loopkin.cli``."""

import sys

from loopkin.cli import main

sys.exit(main())
