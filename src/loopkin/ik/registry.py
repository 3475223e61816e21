"""The closed-form IK families by the name an arm's registry entry gives (``ArmSpec.analytic``), and the choice of
the IK stage for an arm and a task (:func:`path_ik`).

Adding a family is one new module with an :class:`~loopkin.ik.family.AnalyticFamily` subclass and one line in
:data:`FAMILIES` (or :func:`register` at run time, as the tests do with a toy arm).
"""

from __future__ import annotations

from loopkin.arms.base import Arm
from loopkin.errors import InvalidInput
from loopkin.ik.analytic import PaperClosedForm
from loopkin.ik.family import AnalyticFamily, NumericalIK, PathIK
from loopkin.ik.ur import URClosedForm

#: The IK solvers ``solve_arm(ik=...)`` accepts.
IK_SOLVERS = ("analytic", "numerical")

#: Closed-form families by ``ArmSpec.analytic``.
FAMILIES: dict[str, AnalyticFamily] = {
    "paper": PaperClosedForm(),
    "ur": URClosedForm(),
}


def register(name: str, family: AnalyticFamily) -> None:
    """Make ``family`` the closed form of every arm whose ``spec.analytic`` is ``name`` (replacing any)."""
    FAMILIES[name] = family


def analytic_family(arm: Arm, mode: str) -> AnalyticFamily | None:
    """The closed-form family that solves ``arm`` with orientation ``mode``, or None."""
    family = FAMILIES.get(arm.spec.analytic) if arm.spec.analytic is not None else None
    return family if family is not None and family.supports(arm.spec, mode) else None


def path_ik(arm: Arm, mode: str, ik: str | None) -> PathIK:
    """The IK stage for ``arm`` and orientation ``mode``: ``ik`` "analytic" (the arm's closed form for the task),
    "numerical" (any arm), or None (analytic where the arm has it for the task, else numerical).

    Raises :class:`InvalidInput` (parameter ``ik``) for an unknown solver or a closed form the arm lacks for the
    task.
    """
    if ik is not None and ik not in IK_SOLVERS:
        raise InvalidInput("ik", f"unknown solver {ik!r}", "one of " + ", ".join(IK_SOLVERS))
    family = analytic_family(arm, mode)
    if ik == "numerical" or (ik is None and family is None):
        return NumericalIK(reference=family)
    if family is None:
        known = FAMILIES.get(arm.spec.analytic) if arm.spec.analytic is not None else None
        hint = "" if known is None else known.other_modes_hint
        raise InvalidInput("ik", f"{arm.name} has no closed-form IK for orientation {mode!r}", "ik numerical" + hint)
    return family
