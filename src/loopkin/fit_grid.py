"""The closed-form fit's grid and its jerk rule: the defaults and bounds that the fit (:mod:`loopkin.feasibility`),
the parameter table (:mod:`loopkin.params`), the Python API and the HTTP models share, written once here.

A bottom-layer module (it imports nothing): the parameter table sits above pydantic, the fit above Pinocchio, and
both read these from here.
"""

from __future__ import annotations

#: Samples of u along the whole path for the closed-form bounds (``fit_samples``; more on longer pieces, at least
#: :data:`loopkin.feasibility.motion.MIN_PER_PIECE` on each smooth piece).
FIT_SAMPLES = 1500
#: The fewest samples the fit takes along the path (``loopkin fit --fit-samples``).
FIT_MIN_SAMPLES = 10
#: How the fit treats jerk impulses (acceleration jumps on a jerk-limited joint): no speed is feasible
#: (``infeasible``, the default), or the jerk limit applies between the jumps only (``ignore``).
JERK_IMPULSES = ("infeasible", "ignore")
#: The default of ``jerk_impulses``.
DEFAULT_JERK_IMPULSES = JERK_IMPULSES[0]
