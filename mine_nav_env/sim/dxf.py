"""Mine plans from CAD: the walls and the route of a scenario read from a DXF drawing (ezdxf).

``read_plan`` returns plain data in the scenario file's schema (``walls``, ``route``), which
``scenario_from_dict`` then validates like any scenario file. Curves (ARC, CIRCLE, bulged
LWPOLYLINE/POLYLINE segments, SPLINE, ELLIPSE) are flattened to straight segments within
``tolerance`` of the curve, in metres.
"""

from __future__ import annotations

import math
import warnings
from collections import Counter
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from mine_nav_common.options import positive

PATH_TYPES = ("LINE", "LWPOLYLINE", "POLYLINE", "ARC", "CIRCLE", "ELLIPSE", "SPLINE")
"""The DXF entity types read as walls or route; others on those layers are skipped with a warning."""


@dataclass(frozen=True)
class PlanConfig:
    """Which parts of a DXF drawing make the scenario, and how they are read."""

    walls_layer: str = "WALLS"
    """Layer whose entities are the roadway's walls (its outline)."""
    route_layer: str = "ROUTE"
    """Layer holding one polyline (or line, arc, spline): the route, from its first vertex to its last."""
    units: str | None = None
    """Drawing unit, overriding the header's ``$INSUNITS``: an ezdxf unit name such as 'm', 'mm',
    'cm', 'ft', 'in'; None: the header's (a unitless drawing is read as metres)."""
    tolerance: float = 0.05
    """Largest distance between a curve and its flattened segments, m."""

    def __post_init__(self) -> None:
        positive(self, "tolerance")
        for name in ("walls_layer", "route_layer"):
            if not isinstance(getattr(self, name), str) or not getattr(self, name):
                raise ValueError(f"PlanConfig.{name} must be a layer name (a non-empty string)")
        if self.units is not None and self.units not in _unit_names():
            raise ValueError(f"PlanConfig.units: {self.units!r} is not a unit; valid units: {sorted(_unit_names())}")


def _unit_names() -> dict[str, int]:
    from ezdxf import units

    return {name: code for code in range(1, 21) if (name := units.decode(code)) is not None}


class PlanError(ValueError):
    """A DXF plan cannot be read as a scenario: names the file and what is wrong."""


def read_plan(path: str | Path, config: PlanConfig | None = None) -> dict[str, Any]:
    """Walls and route of the DXF drawing at ``path``, in metres, as ``{"walls": [...], "route": [...]}``."""
    import ezdxf
    from ezdxf import path as ezpath
    from ezdxf import units

    cfg = config or PlanConfig()
    try:
        doc = ezdxf.readfile(str(path))
    except OSError as exc:
        raise PlanError(f"{path}: cannot read the file ({exc})") from None
    except ezdxf.DXFStructureError as exc:
        raise PlanError(f"{path}: not a valid DXF file ({exc})") from None
    if cfg.units is not None:
        code = _unit_names()[cfg.units]
    else:
        code = int(doc.header.get("$INSUNITS", 0))
        if code == 0:
            code = units.M  # unitless drawings: metres, as mine plans are drawn
    try:
        scale = units.conversion_factor(code, units.M)
    except (TypeError, ValueError):
        raise PlanError(
            f"{path}: drawing unit {units.unit_name(code)} ($INSUNITS {code}) has no length in metres; pass units="
        ) from None
    msp = doc.modelspace()
    present = sorted({layer.dxf.name for layer in doc.layers} | {e.dxf.layer for e in msp})

    def polylines(layer: str) -> list[list[list[float]]]:
        if layer.lower() not in (name.lower() for name in present):
            raise PlanError(f"{path}: no layer {layer!r}; layers present: {present}")
        entities = [e for e in msp if e.dxf.layer.lower() == layer.lower()]
        skipped = Counter(e.dxftype() for e in entities if e.dxftype() not in PATH_TYPES)
        if skipped:
            counts = ", ".join(f"{n} {kind}" for kind, n in sorted(skipped.items()))
            warnings.warn(
                f"{path}: layer {layer!r}: skipped {counts} (not walls: only {', '.join(PATH_TYPES)})", stacklevel=3
            )
        out = []
        for e in entities:
            if e.dxftype() not in PATH_TYPES:
                continue
            p = ezpath.make_path(
                e, segments=4
            )  # arcs as 4 Beziers each: then the flattening, not the fit, bounds the error
            pts = [[v.x * scale, v.y * scale] for v in p.flattening(cfg.tolerance / scale)]
            pts = [q for i, q in enumerate(pts) if i == 0 or math.dist(q, pts[i - 1]) > 1e-9]
            if len(pts) >= 2:
                out.append(pts)
        if not out:
            kinds = sorted(Counter(e.dxftype() for e in entities).items())
            raise PlanError(
                f"{path}: layer {layer!r} has no {'/'.join(PATH_TYPES)} entities (it has {dict(kinds) or 'none'})"
            )
        return out

    walls = polylines(cfg.walls_layer)
    route = polylines(cfg.route_layer)
    if len(route) != 1:
        raise PlanError(f"{path}: layer {cfg.route_layer!r} must hold one polyline (the route), found {len(route)}")
    return {"name": Path(path).stem, "walls": walls, "route": route[0]}
