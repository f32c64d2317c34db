"""Angles, one definition for every package (compiled, so that numba code can call it too)."""

from __future__ import annotations

import math

import numba


@numba.njit(cache=True)
def wrap_angle(a: float) -> float:
    """An angle wrapped to [-pi, pi), rad."""
    return (a + math.pi) % (2.0 * math.pi) - math.pi


__all__ = ["wrap_angle"]
