"""Plain-array 2-D geometry: polylines, segments, route projection (numba where hot)."""

from __future__ import annotations

import math

import numba
import numpy as np


def clamp(x: float, lo: float, hi: float) -> float:
    """x limited to [lo, hi] (for Python floats in hot paths, where it beats max(lo, min(hi, x)))."""
    return lo if x < lo else hi if x > hi else x


def polylines_to_segments(polylines: list[np.ndarray] | tuple[np.ndarray, ...]) -> np.ndarray:
    """Stack polylines ((n, 2) arrays) into an (m, 4) float64 array of segments x1, y1, x2, y2."""
    parts = [np.hstack([p[:-1], p[1:]]) for p in polylines if len(p) >= 2]
    if not parts:
        return np.zeros((0, 4))
    segs = np.ascontiguousarray(np.vstack(parts), dtype=np.float64)
    keep = np.hypot(segs[:, 2] - segs[:, 0], segs[:, 3] - segs[:, 1]) > 1e-9
    return segs[keep]


def point_segment_distance(points: np.ndarray, segs: np.ndarray) -> np.ndarray:
    """Distance from each point (k, 2) to the nearest of the segments (m, 4); returns (k,)."""
    p = np.asarray(points, dtype=np.float64).reshape(-1, 1, 2)
    a, b = segs[None, :, 0:2], segs[None, :, 2:4]
    ab = b - a
    t = np.clip(((p - a) * ab).sum(-1) / np.maximum((ab * ab).sum(-1), 1e-18), 0.0, 1.0)
    d = p - (a + t[..., None] * ab)
    return np.sqrt((d * d).sum(-1)).min(axis=1) if segs.size else np.full(len(p), np.inf)


def segments_intersect(s1: np.ndarray, s2: np.ndarray) -> np.ndarray:
    """Boolean (k, m) matrix: does segment i of s1 (k, 4) properly cross segment j of s2 (m, 4)?"""
    p, r = s1[:, None, 0:2], s1[:, None, 2:4] - s1[:, None, 0:2]
    q, s = s2[None, :, 0:2], s2[None, :, 2:4] - s2[None, :, 0:2]
    rxs = r[..., 0] * s[..., 1] - r[..., 1] * s[..., 0]
    qp = q - p
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        t = (qp[..., 0] * s[..., 1] - qp[..., 1] * s[..., 0]) / rxs
        u = (qp[..., 0] * r[..., 1] - qp[..., 1] * r[..., 0]) / rxs
    return (np.abs(rxs) > 1e-12) & (t >= 0) & (t <= 1) & (u >= 0) & (u <= 1)


def cumulative_length(polyline: np.ndarray) -> np.ndarray:
    """Arc length at each vertex of a polyline, starting at 0."""
    return np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(polyline, axis=0).T))])


def pose_on_route(route: np.ndarray, s: float, lateral: float, yaw: float) -> tuple[float, float, float]:
    """The pose ``s`` m along a route polyline, ``lateral`` m to its left, yawed ``yaw`` rad off it."""
    seg = np.hypot(*np.diff(route, axis=0).T)
    cum = np.concatenate([[0.0], np.cumsum(seg)])
    s = float(np.clip(s, 0.0, cum[-1] - 1e-6))
    i = int(np.searchsorted(cum, s, side="right") - 1)
    t = (s - cum[i]) / seg[i]
    p = route[i] + t * (route[i + 1] - route[i])
    d = (route[i + 1] - route[i]) / seg[i]
    return float(p[0] - d[1] * lateral), float(p[1] + d[0] * lateral), math.atan2(d[1], d[0]) + yaw


def resample(polyline: np.ndarray, spacing: float) -> np.ndarray:
    """Resample a polyline at (about) even spacing, keeping both ends and every corner's position."""
    s = cumulative_length(polyline)
    if s[-1] <= 0:
        return polyline.copy()
    n = max(math.ceil(s[-1] / spacing), 1)
    t = np.linspace(0.0, s[-1], n + 1)
    t = np.unique(np.concatenate([t, s]))
    return np.column_stack([np.interp(t, s, polyline[:, 0]), np.interp(t, s, polyline[:, 1])])


@numba.njit(cache=True)
def project_on_route(px: float, py: float, route: np.ndarray, cum_s: np.ndarray, s_hint: float, window: float):
    """Project a point on the route within [s_hint - window, s_hint + window].

    Returns (s, signed lateral offset (left positive), tangent heading, segment index).
    """
    best_d2 = np.inf
    best = (0.0, 0.0, 0.0, 0)
    for i in range(route.shape[0] - 1):
        if cum_s[i + 1] < s_hint - window or cum_s[i] > s_hint + window:
            continue
        ax, ay = route[i, 0], route[i, 1]
        ex, ey = route[i + 1, 0] - ax, route[i + 1, 1] - ay
        ll = ex * ex + ey * ey
        if ll == 0.0:  # a repeated vertex: nothing to project on
            continue
        t = ((px - ax) * ex + (py - ay) * ey) / ll
        t = min(1.0, max(0.0, t))
        dx, dy = px - (ax + t * ex), py - (ay + t * ey)
        d2 = dx * dx + dy * dy
        if d2 < best_d2:
            best_d2 = d2
            seg_len = math.sqrt(ll)
            lateral = (ex * (py - ay) - ey * (px - ax)) / seg_len
            best = (cum_s[i] + t * seg_len, lateral, math.atan2(ey, ex), i)
    return best
