"""The kinds of loopkin's parameters: how a value is parsed from the command line, what JSON schema says of it, how
it is checked. A row of the table is :class:`loopkin.params.row.Param`; the table itself is :mod:`loopkin.params`."""

from __future__ import annotations

import argparse
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from decimal import Decimal, InvalidOperation
from pathlib import Path
from typing import Any

from loopkin.errors import InvalidInput
from loopkin.inputs import MAX_MAGNITUDE


def parse_float(text: str) -> float:
    try:
        return float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None


def parse_floats(text: str, counts: tuple[int, ...], expected: str) -> tuple[float, ...]:
    """Comma-separated floats, as many as one of ``counts``; else an argparse error naming what was ``expected``."""
    try:
        values = tuple(float(p) for p in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not numbers; expected {expected}") from None
    if len(values) not in counts:
        raise argparse.ArgumentTypeError(f"{text!r} has {len(values)} values; expected {expected}")
    return values


def parse_whole(
    text: str,
    minimum: int | None = None,
    maximum: int | None = None,
    *,
    noun: str = "a whole number",
    below: str = " is too few; expected",
) -> int:
    """An integer, ≥ ``minimum`` and ≤ ``maximum`` where given; else an argparse error: ``'TEXT' is not {noun}``,
    with both bounds ``'TEXT' is out of range; expected MIN to MAX``, else ``'TEXT'{below} at least MIN``."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not {noun}") from None
    if minimum is not None and maximum is not None:
        if not minimum <= value <= maximum:
            raise argparse.ArgumentTypeError(f"{text!r} is out of range; expected {minimum} to {maximum}")
    elif minimum is not None and value < minimum:
        raise argparse.ArgumentTypeError(f"{text!r}{below} at least {minimum}")
    return value


def parse_swept(text: str, expected: str = "A,B,C or START:STOP:COUNT") -> tuple[float, ...]:
    """The list syntax of every swept option: ``a,b,c`` (the values), ``start:stop:count`` (``count`` values evenly
    spaced from ``start`` to ``stop``, both included) or one number; an argparse error naming ``expected``."""
    parts = text.split(":")
    try:
        if len(parts) == 3:
            a, b, n = float(parts[0]), float(parts[1]), int(parts[2])
            if n < 1 or (n == 1 and a != b):
                raise ValueError
            return tuple(a + (b - a) * i / (n - 1) for i in range(n)) if n > 1 else (a,)
        if len(parts) == 1:
            return tuple(float(p) for p in text.split(","))
    except ValueError:
        pass
    raise argparse.ArgumentTypeError(f"{text!r}: expected {expected}")


class Kind:
    """What a parameter's values are: its Python type, how its CLI text is parsed, what JSON schema says of it."""

    python: type = str

    def parse(self, text: str) -> Any:
        return text

    def schema(self) -> dict[str, Any]:
        return {}

    def cli_options(self, metavar: str | None) -> dict[str, Any]:
        """The ``add_argument`` keywords of an option of this kind."""
        return {"type": self.parse, "metavar": metavar}

    def check(self, name: str, value: Any, expected: str) -> Any:
        """``value`` (given, not None) if this kind admits it; else :class:`InvalidInput` naming ``name``. Values of
        most kinds are checked by the library, in its own words; numbers here, where the library would overflow."""
        return value


@dataclass(frozen=True)
class Number(Kind):
    """A real number in (``low``, ``high``] (``low`` included when ``closed``), finite; None: no bound."""

    low: float | None = 0.0
    high: float | None = MAX_MAGNITUDE
    closed: bool = False
    python: type = float

    def parse(self, text: str) -> float:
        return parse_float(text)

    def schema(self) -> dict[str, Any]:
        out: dict[str, Any] = {}
        if self.low is not None:
            out["minimum" if self.closed else "exclusiveMinimum"] = self.low
        if self.high is not None:
            out["maximum"] = self.high
        return out

    def admits(self, value: float) -> bool:
        low_ok = self.low is None or (value >= self.low if self.closed else value > self.low)
        return math.isfinite(value) and low_ok and (self.high is None or value <= self.high)

    def check(self, name: str, value: Any, expected: str) -> Any:
        if isinstance(value, bool) or not isinstance(value, int | float) or not self.admits(float(value)):
            raise InvalidInput(name, f"{value!r} is out of range", expected)
        return value


@dataclass(frozen=True)
class EpochTime(Number):
    """A time as seconds since the epoch, ≥ 0; on the CLI decimal text read exactly to the nanosecond, so parsed
    into integer nanoseconds (:meth:`nanoseconds`, also for a JSON number)."""

    low: float | None = 0.0
    high: float | None = None
    closed: bool = True

    def parse(self, text: str) -> int:
        try:
            seconds = Decimal(text)
        except InvalidOperation:
            raise argparse.ArgumentTypeError(f"{text!r} is not a number of seconds") from None
        if not seconds.is_finite():
            raise argparse.ArgumentTypeError(f"{text!r} is not a finite number of seconds")
        return int((seconds * 1_000_000_000).to_integral_value())

    def nanoseconds(self, seconds: float) -> int:
        """``seconds`` (a JSON number) as integer nanoseconds, through its shortest decimal text."""
        return self.parse(repr(seconds))


@dataclass(frozen=True)
class Whole(Kind):
    """A whole number from ``low`` to ``high`` (None: unbounded); ``checked``: the CLI's parser checks the bounds."""

    low: int | None = None
    high: int | None = None
    checked: bool = True
    python: type = int

    def parse(self, text: str) -> int:
        if not self.checked:
            return parse_whole(text)
        return parse_whole(text, self.low, self.high)

    def schema(self) -> dict[str, Any]:
        bounds = {"minimum": self.low, "maximum": self.high}
        return {k: v for k, v in bounds.items() if v is not None}


@dataclass(frozen=True)
class Floats(Kind):
    """A list of ``counts`` numbers (a point: ``(3,)``); on the CLI comma-separated; each within ±``high``."""

    counts: tuple[int, ...] = (3,)
    what: str = "three numbers X,Y,Z in metres"
    high: float = MAX_MAGNITUDE
    python: type = list

    def parse(self, text: str) -> tuple[float, ...]:
        return parse_floats(text, self.counts, self.what)

    def schema(self) -> dict[str, Any]:
        return {
            "minItems": min(self.counts),
            "maxItems": max(self.counts),
            "items": {"type": "number", "minimum": -self.high, "maximum": self.high},
        }


@dataclass(frozen=True)
class Points(Kind):
    """At least ``least`` points x, y, z [m]; on the CLI ``X,Y,Z;X,Y,Z;…``."""

    least: int = 3
    python: type = list

    def parse(self, text: str) -> tuple[tuple[float, ...], ...]:
        points = tuple(
            parse_floats(p, (3,), "X,Y,Z;X,Y,Z;… (three numbers per waypoint, in metres)")
            for p in text.split(";")
            if p.strip()
        )
        if len(points) < self.least:
            raise argparse.ArgumentTypeError(f"{text!r} has {len(points)} waypoint(s); expected at least {self.least}")
        return points

    def schema(self) -> dict[str, Any]:
        point = {
            "type": "array",
            "minItems": 3,
            "maxItems": 3,
            "items": {"type": "number", "minimum": -MAX_MAGNITUDE, "maximum": MAX_MAGNITUDE},
        }
        return {"minItems": self.least, "items": point}


@dataclass(frozen=True)
class Choice(Kind):
    """One of ``choices`` (and of ``aliases``, other names of the same)."""

    choices: tuple[str, ...] = ()
    aliases: Mapping[str, str] = field(default_factory=dict)

    def parse(self, text: str) -> str:
        return self.aliases.get(text, text)

    def schema(self) -> dict[str, Any]:
        return {"enum": [*self.choices, *self.aliases]}

    def cli_options(self, metavar: str | None) -> dict[str, Any]:
        return {"type": self.parse, "choices": (*self.choices, *self.aliases)}


@dataclass(frozen=True)
class Names(Kind):
    """A list of names among those ``names()`` gives (read when used: a registry may grow); on the CLI
    comma-separated."""

    names: Callable[[], tuple[str, ...]] = tuple
    noun: str = "a corner strategy"
    python: type = list

    @property
    def choices(self) -> tuple[str, ...]:
        return self.names()

    def parse(self, text: str) -> tuple[str, ...]:
        names = tuple(p.strip() for p in text.split(",") if p.strip())
        for name in names:
            if name not in self.choices:
                raise argparse.ArgumentTypeError(f"{name!r} is not {self.noun}; expected {', '.join(self.choices)}")
        if not names:
            raise argparse.ArgumentTypeError(f"no name given; expected some of {','.join(self.choices)}")
        return names

    def schema(self) -> dict[str, Any]:
        return {"minItems": 1, "items": {"type": "string", "enum": list(self.choices)}}


def parse_pair(text: str) -> tuple[str, float]:
    """``JOINT=VALUE`` with a finite value [rad or m]; else an argparse error."""
    name, sep, value = text.partition("=")
    try:
        number = float(value)
    except ValueError:
        number = math.nan
    if not sep or not name or not math.isfinite(number):
        raise argparse.ArgumentTypeError(f"{text!r} is not JOINT=VALUE with a finite value (rad or m)")
    return name, number


@dataclass(frozen=True)
class Pairs(Kind):
    """Joint → value [rad or m]: on the CLI ``JOINT=VALUE``, repeatable (in order); over HTTP an object."""

    python: type = dict

    def parse(self, text: str) -> tuple[str, float]:
        return parse_pair(text)

    def cli_options(self, metavar: str | None) -> dict[str, Any]:
        return {"type": self.parse, "action": "append", "default": [], "metavar": metavar or "JOINT=VALUE"}


@dataclass(frozen=True)
class Texts(Kind):
    """Text, repeatable on the CLI (in order)."""

    python: type = list

    def cli_options(self, metavar: str | None) -> dict[str, Any]:
        return {"action": "append", "default": [], "metavar": metavar}


@dataclass(frozen=True)
class FilePath(Kind):
    """A file on this machine (the CLI only: the service never reads a path it is sent)."""

    def parse(self, text: str) -> Path:
        return Path(text)


@dataclass(frozen=True)
class Size(Kind):
    """A size in bytes: a whole number, or a number with a unit K, M, G, T (powers of 1024), at least 1 MiB
    (:func:`loopkin.budget.parse_size`)."""

    python: type = int

    def parse(self, text: str) -> int:
        from loopkin.budget import parse_size

        try:
            return parse_size("max_memory", text)
        except InvalidInput as error:
            raise argparse.ArgumentTypeError(f"{error.problem}; expected {error.valid}") from None


@dataclass(frozen=True)
class Flag(Kind):
    python: type = bool

    def cli_options(self, metavar: str | None) -> dict[str, Any]:
        return {"action": "store_true"}
