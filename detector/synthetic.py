"""Synthetic scans with known answers, for tests, benchmarks and checking a configuration."""

from __future__ import annotations

import numpy as np


def _beams(fov_deg: float, step_deg: float) -> np.ndarray:
    """Beam bearings, rad: ``fov_deg`` centred on the x axis at ``step_deg``."""
    return np.deg2rad(-fov_deg / 2 + step_deg * np.arange(round(fov_deg / step_deg) + 1))


def _noisy(ranges: np.ndarray, range_max: float, sigma: float, rng: np.random.Generator | None) -> np.ndarray:
    """Gaussian range noise of ``sigma`` on the returns (not on the beams with none)."""
    if sigma <= 0:
        return ranges
    assert rng is not None
    return ranges + np.where(ranges < range_max, rng.normal(0, sigma, ranges.shape[0]), 0.0)


def corridor_scan(
    left: float,
    right: float,
    yaw: float,
    *,
    fov_deg: float = 270.0,
    step_deg: float = 0.5,
    range_max: float = 20.0,
    sigma: float = 0.0,
    rng: np.random.Generator | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Ranges of a sensor between two infinite parallel walls.

    The walls run along the world x axis at y = +left and y = -right; the sensor sits at the
    origin with heading ``yaw``. In the sensor frame the walls lie at distances ``left`` and
    ``right`` with direction ``-yaw``.
    """
    angles = _beams(fov_deg, step_deg)
    s = np.sin(angles + yaw)
    with np.errstate(divide="ignore", over="ignore"):
        r_left = np.where(s > 1e-12, left / s, np.inf)
        r_right = np.where(s < -1e-12, -right / s, np.inf)
    return _noisy(np.minimum(np.minimum(r_left, r_right), range_max), range_max, sigma, rng), angles


def segments_scan(
    segments: np.ndarray,
    *,
    fov_deg: float = 270.0,
    step_deg: float = 0.5,
    range_max: float = 20.0,
    sigma: float = 0.0,
    rng: np.random.Generator | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Ranges of a sensor at the origin, heading +x, among wall segments (m, 4: x1, y1, x2, y2 in
    the sensor frame, m): the exact nearest hit per beam (range_max where none), brute force."""
    angles = _beams(fov_deg, step_deg)
    d = np.stack([np.cos(angles), np.sin(angles)], axis=1)[:, None, :]  # (n, 1, 2)
    a = np.asarray(segments, dtype=np.float64)[None, :, 0:2]
    e = np.asarray(segments, dtype=np.float64)[None, :, 2:4] - a
    den = d[..., 0] * e[..., 1] - d[..., 1] * e[..., 0]
    with np.errstate(divide="ignore", invalid="ignore"):
        r = (a[..., 0] * e[..., 1] - a[..., 1] * e[..., 0]) / den
        u = (a[..., 0] * d[..., 1] - a[..., 1] * d[..., 0]) / den
    hit = (np.abs(den) > 1e-12) & (r > 0) & (u >= 0) & (u <= 1)
    return _noisy(np.minimum(np.where(hit, r, np.inf).min(axis=1), range_max), range_max, sigma, rng), angles
