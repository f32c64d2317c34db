"""xorshift64* streams for compiled code, seeded by the caller (no global RNG state)."""

from __future__ import annotations

from statistics import NormalDist

import numba
import numpy as np

_INV_2_53 = 1.0 / 9007199254740992.0


@numba.njit(cache=True, inline="always")
def xorshift(x: np.uint64) -> tuple[np.uint64, np.uint64]:
    """One xorshift64* step on a state held in a register: (new state, 64 random bits)."""
    x ^= x >> np.uint64(12)
    x ^= x << np.uint64(25)
    x ^= x >> np.uint64(27)
    return x, x * np.uint64(0x2545F4914F6CDD1D)


@numba.njit(cache=True, inline="always")
def next_u64(state: np.ndarray) -> np.uint64:
    """Advance a one-element uint64 state; return 64 random bits."""
    state[0], out = xorshift(state[0])
    return out


@numba.njit(cache=True, inline="always")
def uniform(state: np.ndarray) -> float:
    """A uniform draw in [0, 1) with 53 random bits."""
    return float(next_u64(state) >> np.uint64(11)) * _INV_2_53


_N_KNOTS = 4096
# the standard normal's quantiles at the cell centres (i + 1/2) / 4096
_QUANTILES = np.array([NormalDist().inv_cdf((i + 0.5) / _N_KNOTS) for i in range(_N_KNOTS)])
# below knot _K (and above its mirror) the inverse CDF bends too fast for linear interpolation:
# there the exact tail is drawn instead (probability (_K + 1/2) / 4096 per side, 0.8 %)
_K = 32
_TAIL = -float(_QUANTILES[_K])  # 2.41
_INV_2_40 = 1.0 / 1099511627776.0


@numba.njit(cache=True)
def normal_tail(state: np.ndarray) -> float:
    """Z conditioned on Z > _TAIL (Marsaglia's exponential rejection, exact)."""
    while True:
        x = -np.log(1.0 - uniform(state)) / _TAIL
        y = -np.log(1.0 - uniform(state))
        if y + y >= x * x:
            return _TAIL + x


@numba.njit(cache=True, inline="always")
def normal_from_bits(u: np.uint64) -> tuple[float, float]:
    """The inverse-CDF part of ``normal`` for 64 random bits: (z, 0.0), or (nan, +-1.0) when
    the bits fall in a tail, which must then be drawn by ``normal_tail`` with that sign."""
    x = float(u >> np.uint64(52)) + float((u >> np.uint64(12)) & np.uint64(0xFFFFFFFFFF)) * _INV_2_40 - 0.5
    if x < _K:
        return np.nan, -1.0
    if x >= _N_KNOTS - 1 - _K:
        return np.nan, 1.0
    j = int(x)
    t = x - j
    return _QUANTILES[j] + t * (_QUANTILES[j + 1] - _QUANTILES[j]), 0.0


@numba.njit(cache=True, inline="always")
def normal(state: np.ndarray) -> float:
    """A standard normal draw: the inverse CDF, linear between 4096 quantiles, exact tails.

    One 64-bit draw gives the position in the table (12 bits for the cell, 40 within it); the
    outer 0.8 % on each side draws the exact tail beyond 2.41 instead. The quantile error of the
    interpolated part is below 1e-4.
    """
    z, tail = normal_from_bits(next_u64(state))
    return z if tail == 0.0 else tail * normal_tail(state)
