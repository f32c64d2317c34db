"""Named fields of a flat observation or feature vector, defined once and read by name everywhere.

LAYOUT = Layout([Field("speed", -1, 1, "speed / max_speed"), Field("command", 0, 1, "one-hot", size=3)])
obs[LAYOUT.speed]      # an int index for a one-value field
obs[LAYOUT.command]    # a slice for a wider one
LAYOUT.table()         # the Num / Name / Min / Max table of a docstring
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass


@dataclass(frozen=True)
class Field:
    """One named part of a vector: ``size`` values, each in [low, high]."""

    name: str
    low: float
    high: float
    doc: str
    size: int = 1


class Layout:
    """Fields laid end to end. Each field name is an attribute: an ``int`` index when the field has
    one value, a ``slice`` when it has several (plain attributes, so reading them costs nothing)."""

    def __init__(self, fields: Iterable[Field]) -> None:
        self.fields: tuple[Field, ...] = tuple(fields)
        start = 0
        self._where: dict[str, int | slice] = {}
        for f in self.fields:
            if f.name in self._where or f.name in vars(type(self)) or f.size < 1:
                raise ValueError(f"Layout: field {f.name!r} is repeated, reserved or empty")
            self._where[f.name] = start if f.size == 1 else slice(start, start + f.size)
            start += f.size
        self.size = start
        self.__dict__.update(self._where)

    def __getattr__(self, name: str) -> int | slice:  # only reached for names that are not fields
        raise AttributeError(f"{name!r} is not a field of this layout; fields: {list(self._where)}")

    def __repr__(self) -> str:
        return f"Layout of {self.size} values:\n{self.table()}"

    def __add__(self, other: Layout) -> Layout:
        return Layout([*self.fields, *other.fields])

    def table(self, indent: str = "") -> str:
        """The layout as a Num / Name / Min / Max / Description table (reStructuredText grid-free form)."""
        rows = [("Num", "Name", "Min", "Max", "Description")]
        for f in self.fields:
            where = self._where[f.name]
            num = str(where) if isinstance(where, int) else f"{where.start}-{where.stop - 1}"
            rows.append((num, f.name, f"{f.low:g}", f"{f.high:g}", f.doc))
        widths = [max(len(r[i]) for r in rows) for i in range(4)]
        rule = indent + " ".join("=" * w for w in widths) + " " + "=" * max(len(r[4]) for r in rows)
        lines = [rule]
        for k, r in enumerate(rows):
            lines.append(indent + " ".join(c.ljust(w) for c, w in zip(r[:4], widths, strict=True)) + " " + r[4])
            if k == 0:
                lines.append(rule)
        lines.append(rule)
        return "\n".join(lines)
