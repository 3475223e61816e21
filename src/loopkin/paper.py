"""The paper's example (Boryga 2014, Table 1, §3), in one place: the corner points B, M, E (3,) [m] in the world
frame, the loop size Δ (distance M to the loop centre O1) [m], the loop speed v_max [m/s], and the sample period
loopkin uses by default [s].

Example
-------
>>> from loopkin.paper import PAPER_B, PAPER_VMAX
>>> PAPER_B, PAPER_VMAX
((0.5, 0.5, 1.0), 0.25)
"""

from __future__ import annotations

PAPER_B = (0.5, 0.5, 1.0)
PAPER_M = (0.54, 0.53, 1.0)
PAPER_E = (0.54, 0.5, 1.0)
PAPER_DELTA = 0.02  # [m]
PAPER_VMAX = 0.25  # [m/s]
DEFAULT_DT = 0.001  # [s]
