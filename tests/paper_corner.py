"""The paper's corner for the tests (Boryga 2014, Table 1), taken from :mod:`loopkin.paper`, the one place that
holds it: the points ``B``, ``M``, ``E`` (3,) [m] and ``CORNER = (B, M, E)``, the loop size ``DELTA`` [m] and the
loop speed ``VMAX`` [m/s]. Its plan is tests/conftest.py's session fixture ``paper_plan`` (and ``paper_samples``,
sampled every 1 ms); tests/test_paper.py checks these numbers against the paper's Table 1."""

from __future__ import annotations

from loopkin.paper import PAPER_B as B
from loopkin.paper import PAPER_DELTA as DELTA
from loopkin.paper import PAPER_E as E
from loopkin.paper import PAPER_M as M
from loopkin.paper import PAPER_VMAX as VMAX

__all__ = ["CORNER", "DELTA", "VMAX", "B", "E", "M"]

CORNER = (B, M, E)
