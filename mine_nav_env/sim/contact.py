"""Exact wall contact and clearance of the loader's two bodies, on a uniform grid of the walls.

Contact ends an episode, so the walls never need to push back: instead of thousands of pymunk
segment shapes (slow to create from Python, and streamed in as the loader moves), each body's rectangle is tested exactly
against the wall segments near it, after every physics sub-step. A segment is looked up through
a uniform grid built once per roadway, so the cost does not grow with the roadway's length.
"""

from __future__ import annotations

import math

import numba
import numpy as np

CELL = 2.0  # m: grid cell size


@numba.njit(cache=True)
def _build_grid(segs, cell):
    x0 = min(segs[:, 0].min(), segs[:, 2].min())
    y0 = min(segs[:, 1].min(), segs[:, 3].min())
    nx = int((max(segs[:, 0].max(), segs[:, 2].max()) - x0) / cell) + 1
    ny = int((max(segs[:, 1].max(), segs[:, 3].max()) - y0) / cell) + 1
    m = segs.shape[0]
    lo = np.empty((m, 2), dtype=np.int64)
    hi = np.empty((m, 2), dtype=np.int64)
    count = np.zeros(nx * ny + 1, dtype=np.int64)
    for j in range(m):
        lo[j, 0] = int((min(segs[j, 0], segs[j, 2]) - x0) / cell)
        hi[j, 0] = int((max(segs[j, 0], segs[j, 2]) - x0) / cell)
        lo[j, 1] = int((min(segs[j, 1], segs[j, 3]) - y0) / cell)
        hi[j, 1] = int((max(segs[j, 1], segs[j, 3]) - y0) / cell)
        for ix in range(lo[j, 0], hi[j, 0] + 1):
            for iy in range(lo[j, 1], hi[j, 1] + 1):
                count[ix * ny + iy + 1] += 1
    start = np.cumsum(count)
    items = np.empty(start[-1], dtype=np.int64)
    fill = start[:-1].copy()
    for j in range(m):
        for ix in range(lo[j, 0], hi[j, 0] + 1):
            for iy in range(lo[j, 1], hi[j, 1] + 1):
                items[fill[ix * ny + iy]] = j
                fill[ix * ny + iy] += 1
    return np.array([x0, y0, cell, nx, ny]), np.concatenate((start, items))


class WallGrid:
    """The wall segments (m, 4: x1, y1, x2, y2 in m) binned into square cells of ``CELL`` m.

    ``index`` holds the cells' start offsets into it (nx * ny + 1 of them) followed by the
    segment numbers; ``params`` the grid origin x, y (m), cell size (m), nx and ny.
    """

    def __init__(self, segments: np.ndarray) -> None:
        self.segments = np.ascontiguousarray(segments, dtype=np.float64)
        if self.segments.shape[0] == 0:
            self.params = np.array([0.0, 0.0, CELL, 1.0, 1.0])
            self.index = np.zeros(2, dtype=np.int64)
        else:
            self.params, self.index = _build_grid(self.segments, CELL)


@numba.njit(cache=True, inline="always")
def _point_box(px, py, x0, x1, h):
    dx = max(x0 - px, 0.0, px - x1)
    dy = max(-h - py, 0.0, py - h)
    return math.sqrt(dx * dx + dy * dy)


@numba.njit(cache=True, inline="always")
def _point_segment(px, py, ax, ay, bx, by):
    ex, ey = bx - ax, by - ay
    ll = ex * ex + ey * ey
    t = min(1.0, max(0.0, ((px - ax) * ex + (py - ay) * ey) / ll)) if ll > 0.0 else 0.0
    dx, dy = px - ax - t * ex, py - ay - t * ey
    return math.sqrt(dx * dx + dy * dy)


@numba.njit(cache=True)
def segment_box_distance(ax, ay, bx, by, x0, x1, h):
    """Distance between segment a-b and the box [x0, x1] x [-h, h] (0 when they meet), m."""
    # Liang-Barsky clip of a-b against the box: any part left inside means they meet
    t0, t1 = 0.0, 1.0
    dx, dy = bx - ax, by - ay
    meets = True
    for p, q in ((-dx, ax - x0), (dx, x1 - ax), (-dy, ay + h), (dy, h - ay)):
        if p == 0.0:
            if q < 0.0:
                meets = False
                break
        else:
            r = q / p
            if p < 0.0:
                t0 = max(t0, r)
            else:
                t1 = min(t1, r)
            if t0 > t1:
                meets = False
                break
    if meets:
        return 0.0
    # disjoint convex sets: the closest pair has a vertex of one of them
    d = min(_point_box(ax, ay, x0, x1, h), _point_box(bx, by, x0, x1, h))
    for cx, cy in ((x0, -h), (x1, -h), (x1, h), (x0, h)):
        d = min(d, _point_segment(cx, cy, ax, ay, bx, by))
    return d


@numba.njit(cache=True)
def _wall_distance(segs, index, params, x, y, af, ar):
    """Smallest distance from either body's rectangle to a wall segment within reach (else inf).

    ``params`` is the grid's (x0, y0, cell, nx, ny) followed by, per body (front, rear), its
    rectangle x0, x1 and half width in its own frame (origin at the articulation joint (x, y),
    pointing along af and ar), then the reach (m).
    """
    best = np.inf
    x_org, y_org, cell = params[0], params[1], params[2]
    nx, ny = int(params[3]), int(params[4])
    reach = params[11]
    n_cells = nx * ny
    for body in range(2):
        th = af if body == 0 else ar
        c, s = math.cos(th), math.sin(th)
        x0, x1, h = params[5 + 3 * body], params[6 + 3 * body], params[7 + 3 * body]
        # the cells under the body's bounding box grown by reach
        xs_lo, xs_hi, ys_lo, ys_hi = np.inf, -np.inf, np.inf, -np.inf
        for lx, ly in ((x0, -h), (x1, -h), (x1, h), (x0, h)):
            wx, wy = x + c * lx - s * ly, y + s * lx + c * ly
            xs_lo, xs_hi = min(xs_lo, wx), max(xs_hi, wx)
            ys_lo, ys_hi = min(ys_lo, wy), max(ys_hi, wy)
        i0 = max(0, math.floor((xs_lo - reach - x_org) / cell))
        i1 = min(nx - 1, math.floor((xs_hi + reach - x_org) / cell))
        j0 = max(0, math.floor((ys_lo - reach - y_org) / cell))
        j1 = min(ny - 1, math.floor((ys_hi + reach - y_org) / cell))
        for ix in range(i0, i1 + 1):
            for iy in range(j0, j1 + 1):
                k = ix * ny + iy
                # a segment in several cells is tested once per cell: cheaper than de-duplicating
                for n in range(index[k], index[k + 1]):
                    j = index[n_cells + 1 + n]
                    ux, uy = segs[j, 0] - x, segs[j, 1] - y  # segment in the body frame
                    vx, vy = segs[j, 2] - x, segs[j, 3] - y
                    ax, ay, bx, by = c * ux + s * uy, -s * ux + c * uy, c * vx + s * vy, -s * vx + c * vy
                    # the gap between the segment's bounding box and the box bounds the distance below
                    gx = max(x0 - max(ax, bx), 0.0, min(ax, bx) - x1)
                    gy = max(-h - max(ay, by), 0.0, min(ay, by) - h)
                    if gx * gx + gy * gy < best * best:
                        best = min(best, segment_box_distance(ax, ay, bx, by, x0, x1, h))
    return best if best <= reach else np.inf


@numba.njit(cache=True)
def _any_within(segs, index, params, xs, ys, afs, ars, limit):
    for k in range(xs.shape[0]):
        if _wall_distance(segs, index, params, xs[k], ys[k], afs[k], ars[k]) < limit:
            return True
    return False


class ContactModel:
    """Exact clearance of the loader's two rectangles from one roadway's walls."""

    def __init__(self, segments: np.ndarray, boxes: np.ndarray, reach: float) -> None:
        """``boxes``: (2, 3) per body (front, rear) x0, x1, half width in its frame, m; ``reach``: m."""
        self.grid = WallGrid(segments)
        self._params = np.concatenate([self.grid.params, np.asarray(boxes, dtype=np.float64).ravel(), [reach]])

    def distance(self, x: float, y: float, front_heading: float, rear_heading: float) -> float:
        """Smallest distance from the rectangles to the walls' centre lines, m (inf beyond the reach)."""
        g = self.grid
        return _wall_distance(g.segments, g.index, self._params, x, y, front_heading, rear_heading)

    def any_within(
        self, xs: np.ndarray, ys: np.ndarray, front_headings: np.ndarray, rear_headings: np.ndarray, limit: float
    ) -> bool:
        """Does the loader come closer than ``limit`` m (at most the reach) to a wall at any of these poses?"""
        g = self.grid
        poses = (np.ascontiguousarray(a, dtype=np.float64) for a in (xs, ys, front_headings, rear_headings))
        return _any_within(g.segments, g.index, self._params, *poses, limit)
