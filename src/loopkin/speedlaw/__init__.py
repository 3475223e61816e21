"""The ``fastest`` speed law: time-optimal, limit-exact s(t) along any loopkin path (issue 24).

Pipeline: :mod:`.joint_path` (q(s), q′, q″, the RNEA split) → :mod:`.constraints` (limits as rows in (s̈, ṡ²)) →
:mod:`.reachability` (controllable sets, greedy pass) → :mod:`.solver` (grid, refinement between gridpoints, corner
speed) → :mod:`.law` (``law(t, order)``, composition with the plan) → :mod:`.verify` (limits measured as ``solve``
would).
"""

from loopkin.speedlaw.law import Active, LawSamples, NodeLaw, cartesian
from loopkin.speedlaw.solver import SpeedLawInfeasible, fastest, held_stretches
from loopkin.speedlaw.verify import Utilisation, solve_law, utilisation

__all__ = [
    "Active",
    "LawSamples",
    "NodeLaw",
    "SpeedLawInfeasible",
    "Utilisation",
    "cartesian",
    "fastest",
    "held_stretches",
    "solve_law",
    "utilisation",
]
