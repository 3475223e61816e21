"""The corner strategies, one object per strategy, found by name in one registry.

Adding a strategy is one new module with a :class:`CornerStrategy` subclass and one line in :data:`REGISTRY`
(or, from outside the package, :func:`register`). Every list of strategy names — ``--corners``, the service's
``corners``, ``loopkin compare``'s entries — is read from here: :func:`strategy_names` (what a corner may be),
:func:`compare_variants` / :func:`compare_names` (what ``compare`` plans, e.g. ``clothoid_loop``).

Examples
--------
>>> from loopkin.paths.strategies import compare_names, strategy_names
>>> strategy_names()
('loop', 'blend', 'stop')
>>> compare_names()
('loop', 'clothoid_loop', 'blend', 'stop')
"""

from __future__ import annotations

from loopkin.errors import InvalidInput
from loopkin.paths.strategies.base import (
    DEFAULT_DELTA,
    DEFAULT_TOLERANCE,
    BuiltCorner,
    Corner,
    CornerSite,
    CornerStrategy,
    PolylineOptions,
    Variant,
)
from loopkin.paths.strategies.blend import Blend
from loopkin.paths.strategies.loop import Loop
from loopkin.paths.strategies.stop import Stop
from loopkin.paths.strategies.transition import TRANSITIONS

#: Every corner strategy by name, in the order they are offered.
REGISTRY: dict[str, CornerStrategy] = {s.name: s for s in (Loop(), Blend(), Stop())}


def register(strategy: CornerStrategy) -> None:
    """Add ``strategy`` under its name; :class:`InvalidInput` if the name is empty or taken."""
    if not strategy.name or strategy.name in REGISTRY:
        raise InvalidInput(
            "strategy", f"cannot register {strategy.name!r}", f"a new name, not one of {', '.join(REGISTRY)}"
        )
    REGISTRY[strategy.name] = strategy


def unregister(name: str) -> None:
    """Remove the strategy ``name`` (one :func:`register` added)."""
    REGISTRY.pop(name, None)


def strategy_names() -> tuple[str, ...]:
    """The names a corner may be given (``loop``, ``blend``, ``stop`` and any registered)."""
    return tuple(REGISTRY)


def strategy(name: str, corner: str = "") -> CornerStrategy:
    """The strategy called ``name``; :class:`InvalidInput` on ``corners`` naming ``corner`` and the choices."""
    found = REGISTRY.get(name)
    if found is None:
        where = f"corner {corner}: " if corner else ""
        raise InvalidInput("corners", f"{where}unknown strategy {name!r}", " or ".join(REGISTRY))
    return found


def compare_variants() -> dict[str, tuple[CornerStrategy, Variant]]:
    """``loopkin compare``'s entries by name (``loop``, ``clothoid_loop``, ``blend``, ``stop``): the strategy
    each plans with and how."""
    return {v.name: (s, v) for s in REGISTRY.values() for v in s.variants}


def compare_names() -> tuple[str, ...]:
    """The names of :func:`compare_variants`, in order."""
    return tuple(compare_variants())


__all__ = [
    "DEFAULT_DELTA",
    "DEFAULT_TOLERANCE",
    "REGISTRY",
    "TRANSITIONS",
    "BuiltCorner",
    "Corner",
    "CornerSite",
    "CornerStrategy",
    "PolylineOptions",
    "Variant",
    "compare_names",
    "compare_variants",
    "register",
    "strategy",
    "strategy_names",
    "unregister",
]
