"""Reading a request's TOML tables at the door: only the known keys, each of its kind, option
texts into their enums; every error names the key (and the file, ``where``). Shared by every
request reader (mission, fleet, airspace), below them all."""

from __future__ import annotations

import math
from collections.abc import Mapping
from enum import Enum
from typing import Any, TypeVar

from gcs_planner.errors import InputError

__all__ = ["only_keys", "typed_value", "option_names", "parse_option"]

E = TypeVar("E", bound=Enum)


def option_names(kind: type[Enum]) -> tuple[str, ...]:
    """The texts of an option enum as requests and the CLI spell them: lower-case names
    (also for the mission's ``AltitudeFrame``, ``Finish`` and ``Firmware``)."""
    return tuple(member.name.lower() for member in kind)


def parse_option(kind: type[E], value: object, field: str | None = None) -> E:
    """The member of ``kind`` spelt ``value`` (or ``value`` if it is one).

    Raises ValueError listing the choices (after ``field``, if given) otherwise.
    """
    if isinstance(value, kind):
        return value
    if isinstance(value, str) and value in option_names(kind):
        return kind[value.upper()]
    name = f"{field} " if field else ""
    raise ValueError(f"{name}must be one of {', '.join(option_names(kind))}, got {value!r}")


def only_keys(table: Mapping[str, Any], allowed: tuple[str, ...], prefix: str,
          where: str | None) -> None:
    for key in table:
        if key not in allowed:
            name = f"{prefix}.{key}" if prefix else key
            raise InputError(f"unknown key; allowed here: {', '.join(allowed)}", path=where,
                             field=name)


def typed_value(table: Mapping[str, Any], key: str, kind: Any, prefix: str,
           where: str | None) -> Any:
    """``table[key]`` checked against ``kind`` (ints are accepted as floats; an option enum
    takes its members' texts, ``options.option_names``), or None."""
    if key not in table:
        return None
    value = table[key]
    name = f"{prefix}.{key}"
    if isinstance(kind, type) and issubclass(kind, Enum):
        try:
            return parse_option(kind, value)
        except ValueError as err:
            raise InputError(str(err), path=where, field=name) from None
    ok = (isinstance(value, kind) and not isinstance(value, bool)) or (
        kind is float and isinstance(value, int) and not isinstance(value, bool))
    if not ok:
        raise InputError(f"must be {_KIND_NAMES[kind]}, got {value!r}", path=where, field=name)
    if kind is float and not math.isfinite(value):
        raise InputError(f"must be finite, got {value!r}", path=where, field=name)
    return float(value) if kind is float else value


_KIND_NAMES = {float: "a number", int: "an integer", str: "a string"}
