"""The ``fastest`` speed law: time-optimal, limit-exact s(t) along any loopkin path (issue 24).

Pipeline: :mod:`.joint_path` (q(s), q′, q″, the RNEA split) → :mod:`.constraints` (limits as rows in (s̈, ṡ²)) →
:mod:`.reachability` (controllable sets, greedy pass) → :mod:`.solver` (refinement between gridpoints; its grid
:mod:`.grid`, its probes :mod:`.probes`, the held corner speed :mod:`.hold`, the binding limits and the error
:mod:`.report`) → :mod:`.law` (``law(t, order)``, composition with the plan) → :mod:`.verify` (limits measured as
``solve`` would). Jerk limits: :mod:`.jerk` (sequential LP on a C¹ x(s); its grid and linear maps
:mod:`.jerk_grid`, its HiGHS model :mod:`.jerk_lp`, held corners :mod:`.jerk_hold`) → :mod:`.smooth` (its law) →
:mod:`.jerk_check` (the final check, where limits bind).
"""

from loopkin.speedlaw.hold import held_stretches
from loopkin.speedlaw.jerk import fastest_jerk
from loopkin.speedlaw.jerk_check import JerkUse, jerk_use
from loopkin.speedlaw.law import Active, LawSamples, NodeLaw, cartesian
from loopkin.speedlaw.report import SpeedLawInfeasible
from loopkin.speedlaw.smooth import SmoothLaw
from loopkin.speedlaw.solver import fastest
from loopkin.speedlaw.timed import TimedPlan, timed
from loopkin.speedlaw.verify import Utilisation, solve_law, utilisation

__all__ = [
    "Active",
    "JerkUse",
    "LawSamples",
    "NodeLaw",
    "SmoothLaw",
    "SpeedLawInfeasible",
    "TimedPlan",
    "Utilisation",
    "cartesian",
    "fastest",
    "fastest_jerk",
    "held_stretches",
    "jerk_use",
    "solve_law",
    "timed",
    "utilisation",
]
