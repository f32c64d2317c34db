"""xorshift64* streams for compiled code, seeded by the caller (no global RNG state)."""

from __future__ import annotations

import numba
import numpy as np

_INV_2_53 = 1.0 / 9007199254740992.0


@numba.njit(cache=True, inline="always")
def next_u64(state: np.ndarray) -> np.uint64:
    """Advance a one-element uint64 state; return 64 random bits."""
    x = state[0]
    x ^= x >> np.uint64(12)
    x ^= x << np.uint64(25)
    x ^= x >> np.uint64(27)
    state[0] = x
    return x * np.uint64(0x2545F4914F6CDD1D)


@numba.njit(cache=True, inline="always")
def uniform(state: np.ndarray) -> float:
    """A uniform draw in [0, 1) with 53 random bits."""
    return float(next_u64(state) >> np.uint64(11)) * _INV_2_53
