"""One row of the parameter table: :class:`Param` (name, kind, default, unit, help, expected, old spellings) and how
it is made into a CLI option (:meth:`Param.add_to`) and an HTTP request field (:meth:`Param.field`)."""

from __future__ import annotations

import argparse
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

from loopkin.params.kinds import Kind


@dataclass(frozen=True)
class Param:
    """One parameter: ``name`` (Python keyword and JSON field), ``kind``, ``default``, ``unit`` ("" for none),
    ``help`` (one line, other parameters as ``{name}``), ``expected`` (what its errors say would be valid),
    ``metavar`` (the CLI's placeholder); old spellings, accepted one release: ``cli_aliases`` (options, without
    ``--``) and ``json_aliases`` (HTTP fields); ``arm_default``: an arm's own value
    (:attr:`loopkin.arms.base.ArmSpec.plan_defaults`) takes the table's default's place where the user gives none
    (the CLI option and the HTTP field are left None, null in JSON, and :meth:`given_or` resolves them where the
    request is made: :class:`loopkin.api.SolveRequest`)."""

    name: str
    kind: Kind
    help: str
    expected: str
    unit: str = ""
    default: Any = None
    metavar: str | None = None
    cli_aliases: tuple[str, ...] = ()
    json_aliases: tuple[str, ...] = ()
    arm_default: bool = False

    @property
    def flag(self) -> str:
        """The CLI option: ``--`` and the name with ``-`` for ``_`` (``--clothoid-length``)."""
        return "--" + self.name.replace("_", "-")

    def text(self, spell: Callable[[str], str], unitless: str = "") -> str:
        """The help with the unit (``unitless`` where it has none), other parameters spelt by ``spell``."""
        words = self.help.format_map(_Spelled(spell))
        if not self.unit:
            return words + unitless
        aside = words.find(" (")  # the unit goes before a parenthesis: "clothoid length [m] (default …)"
        return f"{words} [{self.unit}]" if aside < 0 else f"{words[:aside]} [{self.unit}]{words[aside:]}"

    def add_to(self, parser: Any, **overrides: Any) -> argparse.Action:
        """Add this parameter's option to ``parser``.

        Parameters
        ----------
        parser : argparse.ArgumentParser or argument group
            Where the option goes (a mutually exclusive group too).
        **overrides
            ``add_argument`` keywords that differ for this command (``required``, ``default``, ``help``).

        Returns
        -------
        argparse.Action
            The option: ``--name`` and its old spellings (:attr:`cli_aliases`), ``dest`` the name, the kind's type
            (or choices, or action), the table's default, the help with its unit and other options as ``--x``.

        Examples
        --------
        >>> import argparse
        >>> from loopkin.params import PARAMS
        >>> parser = argparse.ArgumentParser()
        >>> PARAMS["fit_samples"].add_to(parser).option_strings
        ['--fit-samples', '--samples']
        >>> parser.parse_args(["--samples", "300"]).fit_samples
        300
        """
        options: dict[str, Any] = {"dest": self.name, "help": self.text(flag), **self.kind.cli_options(self.metavar)}
        if self.arm_default:  # left None: the arm's own value or the table's, resolved by given_or
            options["help"] += f" (default: {self.default}), or the arm's own where 'loopkin arms' states one"
        elif self.default is not None:
            options["default"] = self.default
        options.update(overrides)
        aliases = tuple("--" + a.replace("_", "-") for a in self.cli_aliases)
        action: argparse.Action = parser.add_argument(self.flag, *aliases, **options)
        return action

    def given_or(self, value: Any, own: Mapping[str, Any]) -> Any:
        """The value to use: ``value`` where the user gave one (not None), else the arm's own ``own[name]`` where
        :attr:`arm_default` allows it, else the table's default.

        Parameters
        ----------
        value : Any
            What the user gave (None: nothing).
        own : Mapping[str, Any]
            The arm's own path options (:attr:`loopkin.arms.base.ArmSpec.plan_defaults`; empty for none).

        Returns
        -------
        Any
            ``value``, the arm's own value or :attr:`default`.

        Examples
        --------
        >>> from loopkin.params import PARAMS
        >>> PARAMS["vmax"].given_or(None, {"vmax": 0.14}), PARAMS["vmax"].given_or(0.3, {"vmax": 0.14})
        (0.14, 0.3)
        >>> PARAMS["vmax"].given_or(None, {})
        0.25
        """
        if value is not None:
            return value
        return own.get(self.name, self.default) if self.arm_default else self.default

    def field(self, *, optional: bool = False, **overrides: Any) -> Any:
        """A pydantic ``Field`` of this parameter, for a request model's annotation.

        Parameters
        ----------
        optional : bool
            Null is allowed too (added to an ``enum``).
        **overrides
            ``Field`` keywords that differ for this model (``default``, ``json_schema_extra``, ``description``).

        Returns
        -------
        pydantic.fields.FieldInfo
            The table's default (tuples as lists), the description with its unit (or "(no unit)"), the schema's
            words of the kind (bounds, ``enum``, ``minItems``/``maxItems``), and the old JSON spellings
            (:attr:`json_aliases`) as validation aliases.

        Examples
        --------
        >>> from loopkin.params import PARAMS
        >>> info = PARAMS["dt"].field()
        >>> info.default, info.json_schema_extra
        (0.001, {'exclusiveMinimum': 0.0, 'maximum': 1000000.0})
        >>> info = PARAMS["vmax"].field()  # the arm's own or the table's, resolved by given_or
        >>> info.default, info.description  # doctest: +ELLIPSIS
        (None, "loop speed v_max [m/s] (null, the default: the one arm's own ... else 0.25)")
        """
        from pydantic import AliasChoices, Field

        schema = self.kind.schema()
        if optional and "enum" in schema:
            schema["enum"] = [*schema["enum"], None]
        options: dict[str, Any] = {"description": self.text(str, " (no unit)"), "json_schema_extra": schema or None}
        if self.json_aliases:
            options["validation_alias"] = AliasChoices(self.name, *self.json_aliases)
        if self.arm_default and "default" not in overrides:  # null: resolved by given_or with the arm's own
            overrides["default"] = None
            table = f'"{self.default}"' if isinstance(self.default, str) else self.default
            options["description"] += (
                f" (null, the default: the one arm's own where `loopkin arms` states one, else {table})"
            )
            if "enum" in schema and None not in schema["enum"]:
                schema["enum"] = [*schema["enum"], None]
        if "default_factory" not in overrides:
            default = overrides.pop("default", self.default)
            options["default"] = list(default) if isinstance(default, tuple) else default
        options.update(overrides)
        return Field(**options)

    def check(self, value: Any) -> Any:
        """``value`` if this parameter's kind admits it; None (not given) passes.

        Parameters
        ----------
        value : Any
            The value given (numbers: finite and within the kind's bounds).

        Returns
        -------
        Any
            ``value`` unchanged.

        Raises
        ------
        InvalidInput
            Naming this parameter, the value, and :attr:`expected`.

        Examples
        --------
        >>> from loopkin.params import PARAMS
        >>> PARAMS["jerk_max"].check(0.5)
        0.5
        >>> PARAMS["jerk_max"].check(1e-200)  # doctest: +ELLIPSIS
        Traceback (most recent call last):
        ...
        loopkin.errors.InvalidInput: jerk_max: 1e-200 is out of range; expected a finite number from 1e-06 ...
        """
        return value if value is None else self.kind.check(self.name, value, self.expected)


class _Spelled(dict[str, str]):
    """``{name}`` in a help text → ``spell(name)``."""

    def __init__(self, spell: Callable[[str], str]) -> None:
        super().__init__()
        self.spell = spell

    def __missing__(self, name: str) -> str:
        return self.spell(name)


def flag(name: str) -> str:
    """The CLI option of parameter ``name``: ``--`` and the name with ``-`` for ``_``."""
    return "--" + name.replace("_", "-")
