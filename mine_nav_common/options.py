"""Frozen config dataclasses: built from user mappings and command lines, with clear errors."""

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


def merge_options(base: Mapping[str, Any], given: Mapping[str, Any]) -> dict[str, Any]:
    """Env options ``given`` over ``base``: a concern given as a mapping updates the base's value of
    that concern (a mapping or a config dataclass) field by field; any other value replaces it."""
    out = dict(base)
    for key, value in given.items():
        current = out.get(key)
        if dataclasses.is_dataclass(current):
            current = dataclasses.asdict(current)
        out[key] = {**current, **value} if isinstance(value, Mapping) and isinstance(current, Mapping) else value
    return out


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


def integer(owner: object, name: str, lo: int, hi: int | None = None) -> None:
    """Raise ``ValueError`` unless the named field is an ``int`` (not a bool) >= lo (and <= hi)."""
    value = getattr(owner, name)
    ok = isinstance(value, int) and not isinstance(value, bool) and value >= lo and (hi is None or value <= hi)
    if not ok:
        bound = f">= {lo}" if hi is None else f"in [{lo}, {hi}]"
        raise ValueError(f"{type(owner).__name__}.{name} must be an integer {bound}, got {value!r}")


def enum_value(enum: type[Enum], value: Any, what: str) -> Any:
    """Coerce ``value`` (member or its value/name) to a member of ``enum``; raise listing options."""
    if isinstance(value, enum):
        return value
    for member in enum:
        if value == member.value or (isinstance(value, str) and value.lower() == member.name.lower()):
            return member
    raise ValueError(f"{what}: {value!r} is not valid; valid options: {[m.value for m in enum]}")


def field_docs(cls: type) -> dict[str, str]:
    """The attribute docstrings of a dataclass (the string literal under each field), by field name."""
    import ast
    import inspect
    import textwrap

    docs: dict[str, str] = {}
    for klass in reversed(cls.__mro__[:-1]):
        try:
            tree = ast.parse(textwrap.dedent(inspect.getsource(klass)))
        except (OSError, TypeError):
            continue
        body = tree.body[0].body if tree.body and isinstance(tree.body[0], ast.ClassDef) else []
        for node, after in zip(body, [*body[1:], None], strict=True):
            if (
                isinstance(node, ast.AnnAssign)
                and isinstance(node.target, ast.Name)
                and isinstance(after, ast.Expr)
                and isinstance(after.value, ast.Constant)
                and isinstance(after.value.value, str)
            ):
                docs[node.target.id] = " ".join(after.value.value.split())
    return docs


def add_config_arguments(parser: Any, cls: type, prefix: str) -> None:
    """One ``--PREFIX-FIELD`` option per field of dataclass ``cls``, its help the field's docstring.

    Numbers, strings, booleans (``--x`` / ``--no-x``), enums (their values as choices), tuples of
    numbers (several values) and mappings (as JSON) are supported, and a field that is itself a
    dataclass (a concern of a composite config) gives ``--PREFIX-FIELD-SUBFIELD`` options; the
    default is the field's own, so :func:`config_from_arguments` passes only what was given on the
    command line.
    """
    _add_arguments(parser, cls, prefix, prefix)


def _add_arguments(parser: Any, cls: type, flags: str, dest: str) -> None:
    import argparse
    import types
    import typing

    hints = typing.get_type_hints(cls)
    docs = field_docs(cls)
    summary = " ".join((cls.__doc__ or "").split("\n\n")[0].split())  # the first paragraph, on one line
    group = parser.add_argument_group(f"{cls.__name__} (--{flags}-*)", summary)
    for f in dataclasses.fields(cls):  # type: ignore[arg-type]
        kind = hints[f.name]
        if dataclasses.is_dataclass(kind):
            _add_arguments(parser, kind, f"{flags}-{f.name.replace('_', '-')}", f"{dest}__{f.name}")
            continue
        origin, args = typing.get_origin(kind), typing.get_args(kind)
        if origin in (typing.Union, types.UnionType) and type(None) in args:
            kind = next(a for a in args if a is not type(None))
            origin, args = typing.get_origin(kind), typing.get_args(kind)
        default = f.default if f.default is not dataclasses.MISSING else f.default_factory()  # type: ignore[misc]
        flag = f"--{flags}-{f.name.replace('_', '-')}"
        help_text = f"{docs.get(f.name, '')} (default: {default!r})".strip()
        opts: dict[str, Any] = {"dest": f"{dest}__{f.name}", "default": argparse.SUPPRESS, "help": help_text}
        if kind is bool:
            group.add_argument(flag, action=argparse.BooleanOptionalAction, **opts)
        elif isinstance(kind, type) and issubclass(kind, Enum):
            group.add_argument(flag, choices=[m.value for m in kind], **opts)
        elif origin is tuple:
            group.add_argument(flag, nargs="+", type=args[0], metavar=args[0].__name__.upper(), **opts)
        elif origin is dict or kind is dict:
            group.add_argument(flag, type=_json_mapping, metavar="JSON", **opts)
        else:
            metavar = {float: "X", int: "N", str: "TEXT"}.get(kind, "VALUE")
            group.add_argument(flag, type=kind, metavar=metavar, **opts)


def _json_mapping(text: str) -> dict[str, Any]:
    import json

    try:
        value = json.loads(text)
    except json.JSONDecodeError as exc:
        raise ValueError(f"not valid JSON: {exc}") from None
    if not isinstance(value, dict):
        raise ValueError(f"expected a JSON object, got {text!r}")
    return value


def config_from_arguments(args: Any, cls: type[T], prefix: str, defaults: Mapping[str, Any] | None = None) -> T:
    """``cls`` from the options :func:`add_config_arguments` added, over ``defaults`` (e.g. from a
    config file) and the dataclass's own defaults where neither was given.

    Tuples given on the command line become tuples; a concern's options update its fields (over
    ``defaults``' value of it); the dataclass validates the values.
    """
    concerns = _dataclass_fields(cls)
    given: dict[str, Any] = {}
    for name, value in vars(args).items():
        if not name.startswith(f"{prefix}__"):
            continue
        value = tuple(value) if isinstance(value, list) else value
        key = name.split("__", 1)[1]
        concern, _, field = key.partition("__")
        if field and concern in concerns:
            given.setdefault(concern, {})[field] = value
        else:
            given[key] = value
    merged = dict(defaults or {})
    for key, value in given.items():
        if key in concerns:
            current = merged.get(key)
            base = dataclasses.asdict(current) if dataclasses.is_dataclass(current) else dict(current or {})
            value = {**base, **value}
        merged[key] = value
    return build(cls, merged, cls.__name__)


def _dataclass_fields(cls: type) -> set[str]:
    """The fields of dataclass ``cls`` whose type is a dataclass (the concerns of a composite config)."""
    import typing

    hints = typing.get_type_hints(cls)
    return {f.name for f in dataclasses.fields(cls) if dataclasses.is_dataclass(hints[f.name])}  # type: ignore[arg-type]
