"""The names a request may use: the arms (and their aliases) and the corner strategies, for the table's choices
(:mod:`loopkin.params`). Light on purpose: the CLI reads them at start-up without loading an arm."""

from __future__ import annotations

#: The arms by name (the paper's three, then example-robot-data's; a test holds this to the registry) and the value
#: that asks for every arm of the paper side by side.
ARM_NAMES = ("anthropomorphic", "scara", "cartesian", "ur3", "ur5", "ur10", "panda", "xarm7", "kinova", "z1")
ALL_ARMS = "all"
#: Other names of the arms (the README's, the maker's): alias → registry name.
ARM_ALIASES = {"jaco2": "kinova"}


def corner_strategies() -> tuple[str, ...]:
    """What a corner may be: the planner's strategies (``corners``, ``--corners``, ``--corner``)."""
    from loopkin.paths.strategies import strategy_names

    return strategy_names()


def compare_strategies() -> tuple[str, ...]:
    """What ``compare`` plans (``strategies``): the corner strategies and their variants (``clothoid_loop``)."""
    from loopkin.paths.strategies import compare_names

    return compare_names()


#: The corner strategies :func:`loopkin.api.compare` compares, as the registry has them at import.
COMPARE_STRATEGIES = compare_strategies()


def arm_name(name: str) -> str:
    """The registry name of arm ``name`` (an alias such as ``jaco2`` → ``kinova``; other names unchanged)."""
    return ARM_ALIASES.get(name, name)
