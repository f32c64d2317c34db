"""Building frozen config dataclasses from user mappings with clear errors."""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from enum import Enum
from typing import Any, TypeVar

T = TypeVar("T")


def build(cls: type[T], options: Mapping[str, Any] | T | None, what: str | None = None) -> T:
    """Return ``cls(**options)``; unknown keys raise ``ValueError`` listing the valid ones.

    ``options`` may already be an instance of ``cls`` (returned as is) or ``None`` (defaults).
    """
    if options is None:
        return cls()
    if isinstance(options, cls):
        return options
    if not isinstance(options, Mapping):
        raise TypeError(f"{what or cls.__name__}: expected a mapping or {cls.__name__}, got {type(options).__name__}")
    names = [f.name for f in dataclasses.fields(cls)]  # type: ignore[arg-type]
    unknown = sorted(set(options) - set(names))
    if unknown:
        raise ValueError(f"{what or cls.__name__}: unknown option(s) {unknown}; valid options: {names}")
    return cls(**options)


def positive(owner: object, *names: str, allow_zero: bool = False) -> None:
    """Raise ``ValueError`` unless every named field is a finite number > 0 (or >= 0)."""
    for name in names:
        value = getattr(owner, name)
        ok = isinstance(value, (int, float)) and math.isfinite(value) and (value >= 0 if allow_zero else value > 0)
        if not ok:
            bound = ">= 0" if allow_zero else "> 0"
            raise ValueError(f"{type(owner).__name__}.{name} must be a finite number {bound}, got {value!r}")


def in_range(owner: object, name: str, lo: float, hi: float) -> None:
    """Raise ``ValueError`` unless the named field lies in the closed interval [lo, hi]."""
    value = getattr(owner, name)
    if not (isinstance(value, (int, float)) and math.isfinite(value) and lo <= value <= hi):
        raise ValueError(f"{type(owner).__name__}.{name} must lie in [{lo}, {hi}], got {value!r}")


def enum_value(enum: type[Enum], value: Any, what: str) -> Any:
    """Coerce ``value`` (member or its value/name) to a member of ``enum``; raise listing options."""
    if isinstance(value, enum):
        return value
    for member in enum:
        if value == member.value or (isinstance(value, str) and value.lower() == member.name.lower()):
            return member
    raise ValueError(f"{what}: {value!r} is not valid; valid options: {[m.value for m in enum]}")
