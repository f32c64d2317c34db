"""The one adapter onto pymunk's internals: its cffi binding of Chipmunk and the raw handles.

The loader's per-sub-step code (``vehicle.ArticulatedVehicle``) calls the Chipmunk functions
that pymunk's public accessors wrap, because those accessors build ``Vec2d`` objects and check
their arguments on every call, which costs more than the physics itself here. These names are
pymunk's private API: ``pyproject.toml`` pins pymunk's minor version, and
``tests/test_vehicle.py::test_chipmunk_adapter_matches_pymunk`` fails loudly when a release
changes them.
"""

from __future__ import annotations

from typing import Any

import pymunk
from pymunk._chipmunk_cffi import lib

FUNCTIONS = (
    "cpBodyApplyForceAtLocalPoint",
    "cpBodyGetAngle",
    "cpBodyGetAngularVelocity",
    "cpBodyGetPosition",
    "cpBodyGetVelocityAtLocalPoint",
    "cpBodySetAngle",
    "cpBodySetPosition",
    "cpSimpleMotorSetRate",
    "cpSpaceStep",
)
"""The Chipmunk functions the vehicle calls through ``lib``."""


def body(b: pymunk.Body) -> Any:
    """The ``cpBody*`` handle of a pymunk body."""
    return b._body


def constraint(c: pymunk.Constraint) -> Any:
    """The ``cpConstraint*`` handle of a pymunk constraint."""
    return c._constraint


def space(s: pymunk.Space) -> Any:
    """The ``cpSpace*`` handle of a pymunk space."""
    return s._space


def missing() -> list[str]:
    """The names this adapter needs that the installed pymunk lacks (empty when all is well)."""
    absent = [name for name in FUNCTIONS if not hasattr(lib, name)]
    probe_body, probe_space = pymunk.Body(1.0, 1.0), pymunk.Space()
    motor = pymunk.SimpleMotor(probe_body, probe_space.static_body, 0.0)
    for obj, attr in ((probe_body, "_body"), (motor, "_constraint"), (probe_space, "_space")):
        if not hasattr(obj, attr):
            absent.append(f"{type(obj).__name__}.{attr}")
    return absent
