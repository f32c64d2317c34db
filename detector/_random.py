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


def _ziggurat_tables() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Marsaglia & Tsang's 128-layer ziggurat for the standard normal (J. Stat. Softw. 5(8), 2000)."""
    m1 = 2147483648.0
    dn = tn = 3.442619855899
    vn = 9.91256303526217e-3
    kn, wn, fn = np.zeros(128), np.zeros(128), np.zeros(128)
    q = vn / np.exp(-0.5 * dn * dn)
    kn[0], wn[0], wn[127] = (dn / q) * m1, q / m1, dn / m1
    fn[0], fn[127] = 1.0, np.exp(-0.5 * dn * dn)
    for i in range(126, 0, -1):
        dn = np.sqrt(-2.0 * np.log(vn / dn + np.exp(-0.5 * dn * dn)))
        kn[i + 1] = (dn / tn) * m1
        tn = dn
        fn[i] = np.exp(-0.5 * dn * dn)
        wn[i] = dn / m1
    return kn, wn, fn


_KN, _WN, _FN = _ziggurat_tables()
_ZIG_R = 3.442619855899


@numba.njit(cache=True, inline="always")
def _zig_draw(state: np.ndarray) -> tuple[int, int]:
    u = next_u64(state)
    # 32 high bits as a signed integer, and 7 other bits for the layer: no shared bits
    return np.int64(u >> np.uint64(32)) - 2147483648, np.int64((u >> np.uint64(25)) & np.uint64(127))


@numba.njit(cache=True)
def _normal_slow(state: np.ndarray, hz: int, iz: int) -> float:
    while True:
        x = hz * _WN[iz]
        if iz == 0:  # the tail beyond r, by Marsaglia's exponential method
            while True:
                x = -np.log(1.0 - uniform(state)) / _ZIG_R
                y = -np.log(1.0 - uniform(state))
                if y + y >= x * x:
                    break
            return _ZIG_R + x if hz > 0 else -_ZIG_R - x
        if _FN[iz] + uniform(state) * (_FN[iz - 1] - _FN[iz]) < np.exp(-0.5 * x * x):
            return x
        hz, iz = _zig_draw(state)
        if abs(hz) < _KN[iz]:
            return hz * _WN[iz]


@numba.njit(cache=True, inline="always")
def normal(state: np.ndarray) -> float:
    """A standard normal draw (ziggurat: one 64-bit draw and a table look-up 99 % of the time)."""
    hz, iz = _zig_draw(state)
    if abs(hz) < _KN[iz]:
        return hz * _WN[iz]
    return _normal_slow(state, hz, iz)
