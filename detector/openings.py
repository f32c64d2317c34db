"""Openings: where the roadway goes, found in one scan (beyond Bi, Duan & Ren 2020).

An opening is a gap in a wall wide enough for the loader: a side branch or crosscut, the mouth
of a T, a stope's exit in the chamber's far wall, a curve's continuation. Every wall the
detector segmented in the scan (each region with a RANSAC line, whatever its heading) serves as
a reference: at each of its ends, the line through its last ``end_fit_length`` m of returns.
Walking outward from the end, beam by beam, each return either lies on the line's extension
(the wall goes on), stops short of it (something in front), or passes through it (free space
beyond). A run of passing beams that starts at the end of the wall, spans at least
``min_width`` along the line and is deep enough (``min_depth``, or ``grazing_slope`` for a
branch seen from far along the drift) is an opening: its mouth is that stretch of the line, ended
early by a return past its deep ones that lies within ``resume_margin`` of the line (the wall
going on beyond the branch, seen at a grazing angle). The branch's axis comes from a wall fitted
among the returns beyond the mouth when one is in view, else from the direction of the free
space beyond it, each with an uncertainty.

Works on plain arrays in the sensor frame, like ``detect``::

    from detector import detect, find_openings
    result = detect(ranges, angles)
    for o in find_openings(result):
        o.bearing, o.range, o.width, o.side, o.axis, o.axis_sigma
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from enum import StrEnum
from pathlib import Path
from typing import NamedTuple

import numba
import numpy as np

from mine_nav_common.angles import wrap_angle
from mine_nav_common.options import build, in_range, positive

from . import _kernel as K
from .core import EdgeResult, beam_trig

# a beam's return relative to a reference line's extension
_UNKNOWN, _WALL, _SHORT, _THROUGH = 0, 1, 2, 3
# gap record fields (one row per gap found by the kernel)
G_REGION, G_DIR, G_TA, G_TB, G_K0, G_K1, G_NTHROUGH, G_BOUNDED, G_NX, G_NY, G_C, G_DEPTH = range(12)
GAP_FIELDS = 12  # NX, NY, C: the reference line n.p = c, n pointing from the sensor towards it
# OpeningsConfig.as_array's fields (lengths in m, angles in rad)
(
    P_MARGIN, P_SLACK, P_LINE_LENGTH, P_WIDTH, P_LINE_DISTANCE, P_END_FIT, P_DEPTH, P_SLOPE, P_MAX_RANGE,
    P_AXIS_LENGTH, P_AXIS_ANGLE, P_BRANCH_WIDTH, P_AHEAD, P_COS_AHEAD, P_MERGE, P_AXIS_SHARE, P_RESUME,
) = range(17)  # fmt: skip


class Side(StrEnum):
    """Where an opening lies, by the wall it is a gap in."""

    LEFT = "left"
    """A gap in a wall left of the heading, running along it."""
    AHEAD = "ahead"
    """A gap in a wall across the heading (a chamber's far wall, a drift's end)."""
    RIGHT = "right"
    """A gap in a wall right of the heading."""


@dataclass(frozen=True)
class OpeningsConfig:
    """How openings are found (lengths in m, angles in deg). The defaults of ``through_margin``,
    ``corner_slack``, ``min_line_length``, ``min_line_distance``, ``merge_distance``,
    ``end_fit_length``, ``min_depth`` and ``grazing_slope`` were chosen by a random search on
    roadways other than the README's (``docs/scratch/openings_search.py``)."""

    min_width: float = 3.2
    """The narrowest mouth reported, m: the loader's width (2.7 m) plus a margin."""
    through_margin: float = 0.65
    """A return farther than this beyond a reference line's extension passes through it; within
    it, the wall goes on, m. Above range noise and wall roughness."""
    corner_slack: float = 2.25
    """The passing beams must start within this distance of the end of the line's inliers
    (rounded corners, break points), m."""
    min_line_length: float = 0.95
    """Reference lines whose inliers span less are not used, m."""
    min_line_distance: float = 0.95
    """Reference lines passing closer than this to the sensor are not used (everything lies beyond them), m."""
    max_range: float = 15.0
    """Openings whose mouth centre lies farther from the sensor are not reported, m (near the
    scanner's range limit every gap is seen at a grazing angle)."""
    merge_distance: float = 1.1
    """Openings found from different reference lines whose centres lie this close are one, m."""
    ahead_angle_deg: float = 20.0
    """An opening whose branch axis (seen in its walls) lies within this angle of the heading is ahead;
    without branch walls in view, one in a wall across the heading is, deg."""
    axis_min_length: float = 3.0
    """A branch wall beyond the mouth must span this much to give the branch axis, m (the longest one does)."""
    axis_min_angle_deg: float = 15.0
    """... and lie at least this far from the reference line's direction, deg."""
    axis_min_share: float = 0.3
    """... and have at least this share of its returns among the beams through the mouth: a T's
    wall across the heading, the far wall of both its branches, shows under half of them
    through each mouth (0.6: ``MineNav-v2``'s commanded branch; 0.3 since ``MineNav-v3``)."""
    branch_width: float = 5.0
    """The width taken for a branch of which one wall is in view, to place its centre line, m."""
    end_fit_length: float = 4.0
    """Each wall's end is walked from along the line through its region's returns within this
    distance of the end, m: the wall's own direction where it ends (a RANSAC line fitted on
    the whole region drifts off a long grazing wall's far end, or a bell's). 0: the region's RANSAC
    line from the end of its inliers (``MineNav-v2``'s and ``-v3``'s commanded branch)."""
    min_depth: float = 1.75
    """The deepest return through a mouth must lie at least this far beyond its line, m (a beam
    without a return counts to the range limit): a rough wall's hollows are no opening. 0: no
    test (``MineNav-v2``'s and ``-v3``'s commanded branch)."""
    grazing_slope: float = 0.6
    """... or, at least ``through_margin`` deep, its returns must rise from the line this steeply
    (their spread across the line over their spread along it): a branch seen from far along
    the drift shows only the edge of its far wall, a rough wall's returns lie along the line.
    0: only ``min_depth`` counts."""
    resume_margin: float = 0.5
    """Past the mouth's deep returns, a return within this distance of the line, across it, is the
    wall going on beyond the branch, and the mouth ends where it lies along the line, m; at most
    ``through_margin``. Seen at a grazing angle, that wall's returns lie metres beyond the line's
    extension in range, so ``through_margin`` passes them through, and a small error in the line's
    direction then runs the mouth on along the wall. Chosen on the openings judge's seed 100
    (README). 0: only ``through_margin`` counts (``MineNav-v2``'s and ``-v3``'s commanded branch)."""

    def __post_init__(self) -> None:
        positive(self, "min_width", "through_margin", "min_line_length", "min_line_distance", "max_range")
        positive(self, "axis_min_length", "branch_width")
        positive(
            self, "corner_slack", "merge_distance", "min_depth", "end_fit_length", "grazing_slope", allow_zero=True
        )
        in_range(self, "resume_margin", 0.0, self.through_margin)
        in_range(self, "ahead_angle_deg", 1.0, 89.0)
        in_range(self, "axis_min_angle_deg", 0.0, 89.0)
        in_range(self, "axis_min_share", 0.05, 1.0)

    @functools.cached_property
    def as_array(self) -> np.ndarray:
        """The parameters in the order the compiled kernels read them (``P_*``; cached)."""
        ahead = math.radians(self.ahead_angle_deg)
        return np.array(
            [
                *(self.through_margin, self.corner_slack, self.min_line_length, self.min_width),
                *(self.min_line_distance, self.end_fit_length, self.min_depth, self.grazing_slope),
                *(self.max_range, self.axis_min_length, math.radians(self.axis_min_angle_deg)),
                *(self.branch_width, ahead, math.cos(ahead), self.merge_distance, self.axis_min_share),
                self.resume_margin,
            ]
        )


class Opening(NamedTuple):
    """A gap in a wall, in the sensor frame (m, rad; angles counter-clockwise from the sensor's x axis).

    An immutable record, a named tuple rather than a frozen dataclass, which takes several times as
    long to build: the environment builds every opening of every scan."""

    bearing: float
    """Direction of the mouth's centre, rad."""
    range: float
    """Distance to the mouth's centre, m."""
    width: float
    """Length of the mouth along its wall, m (a branch at angle a to the wall: its width / sin a)."""
    side: Side
    axis: float
    """Direction of the branch beyond the mouth, pointing away from the sensor's side of the wall, rad."""
    axis_sigma: float
    """One standard deviation of ``axis``, rad."""
    axis_from_walls: bool
    """True when ``axis`` comes from a branch wall in view; False: from the free space beyond the mouth."""
    start: tuple[float, float]
    """The mouth's end nearer the wall the gap was found from (the corner), m."""
    end: tuple[float, float]
    """The mouth's far end, m."""
    bounded: bool
    """False when the far end was not seen (the passing beams ran out of range or field of view):
    the mouth is at least ``width`` wide."""
    support: int
    """Beams through the mouth."""
    axis_crossing: tuple[float, float]
    """Where the branch's centre line crosses the mouth's line, m: half ``branch_width`` from the
    branch wall in view, on the sensor's side of it (from before the mouth a branch's near wall
    faces away, so the wall in view is its far one); the mouth's centre without branch walls in
    view. Where a junction is mined out, its walls stand back from the branch's and this errs
    late by as much; the mouth's near end then lies far back, and its centre early."""
    depth: float
    """How far beyond the mouth's line the deepest return through it lies, m (a beam without a
    return counts to the detector's range limit)."""

    @property
    def centre(self) -> tuple[float, float]:
        return 0.5 * (self.start[0] + self.end[0]), 0.5 * (self.start[1] + self.end[1])

    @property
    def direction(self) -> float:
        """Direction of the mouth's line, from ``start`` to ``end``, rad."""
        return math.atan2(self.end[1] - self.start[1], self.end[0] - self.start[0])


@numba.njit(cache=True)
def _classify(r, cos_k, sin_k, nx, ny, c, rmin, rmax, margin):
    """(class, crossing t along the line direction (-ny, nx)) of one beam against a line n.p = c."""
    den = nx * cos_k + ny * sin_k
    if den <= 1e-9:
        return _UNKNOWN, 0.0
    rc = c / den
    if rc >= rmax:
        return _UNKNOWN, 0.0
    t = -ny * rc * cos_k + nx * rc * sin_k
    if not math.isfinite(r):
        if r > 0.0:  # +inf: no return
            return _THROUGH, t
        return _UNKNOWN, t
    if r <= rmin:
        return _UNKNOWN, t
    if r >= rmax or r > rc + margin:
        return _THROUGH, t
    if r >= rc - margin:
        return _WALL, t
    return _SHORT, t


@numba.njit(cache=True)
def _end_line(ranges, cos_a, sin_a, lo, hi, e, inward, rmin, rmax, length):
    """(nx, ny, c, t_end, sgn, ok): the line through a region's returns within ``length`` m of its
    end beam ``e`` (walking ``inward``), n pointing from the sensor towards it; t_end is the end's
    position along (-ny, nx) and sgn the direction, along it, leaving the region."""
    k = e
    while lo <= k <= hi and not (math.isfinite(ranges[k]) and rmin < ranges[k] < rmax):
        k += inward
    if not lo <= k <= hi:
        return 0.0, 0.0, 0.0, 0.0, 0.0, False
    ex, ey = ranges[k] * cos_a[k], ranges[k] * sin_a[k]
    m, sx, sy, sxx, sxy, syy = 0, 0.0, 0.0, 0.0, 0.0, 0.0
    fx, fy, span = ex, ey, 0.0
    length2 = length * length
    while lo <= k <= hi:
        r = ranges[k]
        if math.isfinite(r) and rmin < r < rmax:
            px, py = r * cos_a[k], r * sin_a[k]
            d = (px - ex) * (px - ex) + (py - ey) * (py - ey)  # squared: hypot costs more than the rest of the loop
            if d > length2:
                break
            m += 1
            sx += px
            sy += py
            sxx += px * px
            sxy += px * py
            syy += py * py
            if d > span:
                fx, fy, span = px, py, d
        k += inward
    if m < 4:
        return 0.0, 0.0, 0.0, 0.0, 0.0, False
    cx, cy = sx / m, sy / m
    vxx, vxy, vyy = sxx / m - cx * cx, sxy / m - cx * cy, syy / m - cy * cy
    ang = 0.5 * math.atan2(2.0 * vxy, vxx - vyy)  # the principal direction
    nx, ny = -math.sin(ang), math.cos(ang)
    c = nx * cx + ny * cy
    if c < 0.0:
        nx, ny, c = -nx, -ny, -c
    t_end, t_in = -ny * ex + nx * ey, -ny * fx + nx * fy
    return nx, ny, c, t_end, (1.0 if t_end >= t_in else -1.0), span > 0.0


@numba.njit(cache=True)
def gaps_kernel(ranges, cos_a, sin_a, regions, nreg, prm, rmin, rmax, out):
    """Walk outward from both ends of every region's wall; record each run of passing beams that
    spans ``min_width`` along the wall's line and is deep enough beyond it.

    ``prm``: ``OpeningsConfig.as_array``; ``rmin``, ``rmax``: the range limits of a return.
    ``out`` rows: the ``G_*`` fields. Returns the number of gaps.
    """
    margin, slack, min_len, min_w = prm[P_MARGIN], prm[P_SLACK], prm[P_LINE_LENGTH], prm[P_WIDTH]
    min_c = prm[P_LINE_DISTANCE]
    end_fit, min_depth, slope, resume = prm[P_END_FIT], prm[P_DEPTH], prm[P_SLOPE], prm[P_RESUME]
    n = ranges.shape[0]
    ng = 0
    for g in range(nreg):
        rec = regions[g]
        if rec[3 + K.L_VALID] <= 0:
            continue
        x0, y0, x1, y1 = rec[3 + K.L_X0], rec[3 + K.L_Y0], rec[3 + K.L_X1], rec[3 + K.L_Y1]
        if math.hypot(x1 - x0, y1 - y0) < min_len:
            continue
        ang = rec[3 + K.L_ANGLE]
        rnx, rny = -math.sin(ang), math.cos(ang)
        rc = rnx * x0 + rny * y0
        if rc < 0.0:
            rnx, rny, rc = -rnx, -rny, -rc
        ta_ = -rny * x0 + rnx * y0
        tb_ = -rny * x1 + rnx * y1
        t_lo, t_hi = min(ta_, tb_), max(ta_, tb_)
        lo, hi = int(rec[0]), int(rec[1])
        for direction in range(2):
            step = -1 if direction == 0 else 1
            k = lo - 1 if direction == 0 else hi + 1
            end_t = last_wall = start_t = far_t = np.nan
            sgn = 1.0
            nx, ny, c = rnx, rny, rc
            if end_fit > 0.0:  # the wall's own direction at this end, from its last returns
                lnx, lny, lc, t_end, lsgn, ok = _end_line(
                    ranges, cos_a, sin_a, lo, hi, hi if step > 0 else lo, -step, rmin, rmax, end_fit
                )
                if ok:
                    nx, ny, c, sgn = lnx, lny, lc, lsgn
                    end_t = last_wall = t_end
            if c < min_c:
                continue
            k_first = k_last = -1
            count = 0
            bounded = False
            deep = 0.0
            d_lo, d_hi, p_lo, p_hi = np.inf, -np.inf, np.inf, -np.inf
            while 0 <= k < n:
                cls, t = _classify(ranges[k], cos_a[k], sin_a[k], nx, ny, c, rmin, rmax, margin)
                if cls == _UNKNOWN:
                    if count > 0 and math.isnan(ranges[k]):  # a missing return inside a run
                        k += step
                        continue
                    break
                if math.isnan(end_t):
                    # the first beam past the region tells which end of the inliers the walk leaves
                    end_t = t_hi if abs(t - t_hi) <= abs(t - t_lo) else t_lo
                    sgn = 1.0 if end_t == t_hi else -1.0
                    last_wall = end_t
                if cls == _THROUGH:
                    if count == 0:
                        if sgn * (t - last_wall) > slack:  # the passing beams begin too far from the wall
                            break
                        start_t, k_first = last_wall, k
                    r_eff = min(ranges[k], rmax) if math.isfinite(ranges[k]) else rmax
                    dk = r_eff * (nx * cos_a[k] + ny * sin_a[k]) - c
                    tk = r_eff * (-ny * cos_a[k] + nx * sin_a[k])
                    if resume > 0.0 and deep >= margin and r_eff < rmax and dk < resume:
                        far_t, bounded = tk, True  # the wall goes on beyond the branch
                        break
                    count += 1
                    k_last, far_t = k, t
                    deep = max(deep, dk)
                    d_lo, d_hi = min(d_lo, dk), max(d_hi, dk)
                    p_lo, p_hi = min(p_lo, tk), max(p_hi, tk)
                elif count == 0:
                    if cls == _WALL and sgn * (t - end_t) <= slack:  # still on the wall (a break point)
                        if sgn * (t - last_wall) > 0.0:
                            last_wall = t
                    else:
                        break
                else:
                    nxt = k + step
                    if cls == _SHORT and 0 <= nxt < n:  # one stray return (dust) inside a run?
                        cls2, _ = _classify(ranges[nxt], cos_a[nxt], sin_a[nxt], nx, ny, c, rmin, rmax, margin)
                        if cls2 == _THROUGH:
                            k += step
                            continue
                    far_t, bounded = t, True
                    break
                k += step
            # a shallow mouth counts when its returns rise steeply from the line (a branch's far wall
            # seen along the drift), not when they lie along it (a rough wall's hollows)
            steep = slope > 0.0 and deep >= margin and d_hi - d_lo >= slope * (p_hi - p_lo)
            if count >= 2 and abs(far_t - start_t) >= min_w and (deep >= min_depth or steep) and ng < out.shape[0]:
                out[ng, G_REGION] = g
                out[ng, G_DIR] = sgn
                out[ng, G_TA] = start_t
                out[ng, G_TB] = far_t
                out[ng, G_K0] = k_first
                out[ng, G_K1] = k_last
                out[ng, G_NTHROUGH] = count
                out[ng, G_BOUNDED] = 1.0 if bounded else 0.0
                out[ng, G_NX], out[ng, G_NY], out[ng, G_C] = nx, ny, c
                out[ng, G_DEPTH] = deep
                ng += 1
    return ng


@numba.njit(cache=True)
def _axis_kernel(ranges, cos_a, sin_a, regions, k0, k1, nx, ny, cx, cy, rmax, min_len, min_angle, min_share):
    """(axis, sigma, wall) of the branch beyond a mouth through beams k0..k1 of centre (cx, cy);
    ``wall`` is the region whose line gave the axis, -1 when the free space did.

    The longest region line among the returns beyond the mouth (at least ``min_share`` of its
    beams through it), at least ``min_len`` m long and ``min_angle`` rad off the reference line
    (n = (nx, ny)), is a branch wall (a bell or a slashed corner gives shorter chords); else the
    mean direction of the free space seen through the mouth.
    """
    ref = math.atan2(nx, -ny)  # the reference line's direction
    best, best_len = -1, 0.0
    for g in range(regions.shape[0]):
        rec = regions[g]
        if rec[3 + K.L_VALID] <= 0:
            continue
        lo, hi = int(rec[K.R_START]), int(rec[K.R_END])
        if min(hi, k1) - max(lo, k0) + 1 < min_share * (hi - lo + 1):
            continue
        length = math.hypot(rec[3 + K.L_X1] - rec[3 + K.L_X0], rec[3 + K.L_Y1] - rec[3 + K.L_Y0])
        d = 2.0 * (rec[3 + K.L_ANGLE] - ref)
        d = abs((d + math.pi) % (2.0 * math.pi) - math.pi) / 2.0  # line directions differ mod pi
        if length >= min_len and d >= min_angle and length > best_len:
            best, best_len = g, length
    if best >= 0:
        a = regions[best, 3 + K.L_ANGLE]
        if math.cos(a) * nx + math.sin(a) * ny < 0:  # point into the branch, away from the sensor's side
            a += math.pi
        sigma = math.sqrt(max(regions[best, 3 + K.L_VAA], 0.0)) + math.radians(1.0)
        return (a + math.pi) % (2.0 * math.pi) - math.pi, sigma, best
    sx = sy = 0.0
    m = k1 - k0 + 1
    dirs = np.empty(m)
    for q in range(m):
        k = k0 + q
        r = ranges[k] if math.isfinite(ranges[k]) else rmax
        r = min(r, rmax)
        d = math.atan2(r * sin_a[k] - cy, r * cos_a[k] - cx)
        dirs[q] = d
        sx += math.sin(d)
        sy += math.cos(d)
    mean = math.atan2(sx, sy)
    spread = 0.0
    for q in range(m):
        e = (dirs[q] - mean + math.pi) % (2.0 * math.pi) - math.pi
        spread += e * e
    return mean, max(math.sqrt(spread / m), math.radians(10.0)), -1


@numba.njit(cache=True)
def _axis_crossing(wall, axis, nx, ny, c, branch_width):
    """(x, y, ok): where the branch's centre line, half ``branch_width`` from the ``wall`` region's
    line on the sensor's side, crosses the mouth's line n.p = c (not ok within 12 deg of parallel)."""
    x0, y0 = wall[3 + K.L_X0], wall[3 + K.L_Y0]
    ax, ay = math.cos(axis), math.sin(axis)
    mx, my = -ay, ax
    if mx * x0 + my * y0 > 0.0:  # the normal towards the sensor, at the origin
        mx, my = -mx, -my
    px, py = x0 + 0.5 * branch_width * mx, y0 + 0.5 * branch_width * my
    den = nx * ax + ny * ay
    if abs(den) < 0.2:
        return 0.0, 0.0, False
    t = (c - nx * px - ny * py) / den
    return px + t * ax, py + t * ay, True


# opening record fields (one row per opening reported, nearest first)
(
    O_BEARING, O_RANGE, O_WIDTH, O_SIDE, O_AXIS, O_SIGMA, O_WALLS, O_AX, O_AY, O_BX, O_BY, O_BOUNDED,
    O_SUPPORT, O_CROSS_X, O_CROSS_Y, O_DEPTH,
) = range(16)  # fmt: skip
OPENING_FIELDS = 16
SIDES = (Side.LEFT, Side.AHEAD, Side.RIGHT)
"""``O_SIDE``'s codes."""


@numba.njit(cache=True)
def openings_kernel(ranges, cos_a, sin_a, regions, prm, range_min, range_max, heading):
    """The openings of a scan as ``O_*`` records, merged and nearest first. ``prm``:
    ``OpeningsConfig.as_array``; ``range_min``, ``range_max``: the detector's; ``heading``: the
    sensor's forward direction in the scan frame, rad."""
    max_range, min_len, min_angle = prm[P_MAX_RANGE], prm[P_AXIS_LENGTH], prm[P_AXIS_ANGLE]
    min_share = prm[P_AXIS_SHARE]
    branch_width, ahead, cos_ahead, merge = prm[P_BRANCH_WIDTH], prm[P_AHEAD], prm[P_COS_AHEAD], prm[P_MERGE]
    hc, hs = math.cos(heading), math.sin(heading)
    gaps = np.empty((2 * regions.shape[0] + 1, GAP_FIELDS))
    reach = min(range_max, max_range + 10.0)
    ng = gaps_kernel(ranges, cos_a, sin_a, regions, regions.shape[0], prm, range_min, reach, gaps)
    found = np.empty((ng, OPENING_FIELDS))
    nf = 0
    for i in range(ng):
        gap = gaps[i]
        nx, ny, c = gap[G_NX], gap[G_NY], gap[G_C]
        tx, ty = -ny, nx
        ax, ay = c * nx + gap[G_TA] * tx, c * ny + gap[G_TA] * ty
        bx, by = c * nx + gap[G_TB] * tx, c * ny + gap[G_TB] * ty
        cx, cy = 0.5 * (ax + bx), 0.5 * (ay + by)
        rng_ = math.hypot(cx, cy)
        if rng_ > max_range:
            continue
        k0, k1 = int(gap[G_K0]), int(gap[G_K1])
        if k1 < k0:
            k0, k1 = k1, k0
        axis, sigma, wall = _axis_kernel(
            ranges, cos_a, sin_a, regions, k0, k1, nx, ny, cx, cy, range_max, min_len, min_angle, min_share
        )
        o = found[nf]
        o[O_CROSS_X], o[O_CROSS_Y] = cx, cy
        if wall >= 0:  # where the branch leads, and its centre line from the wall in view
            px, py, ok = _axis_crossing(regions[wall], axis, nx, ny, c, branch_width)
            if ok:
                o[O_CROSS_X], o[O_CROSS_Y] = px, py
            rel = wrap_angle(axis - heading)
            o[O_SIDE] = 1.0 if abs(rel) < ahead else 0.0 if rel > 0 else 2.0
        else:  # which wall it is a gap in
            across = abs(tx * hc + ty * hs) < cos_ahead
            o[O_SIDE] = 1.0 if across else 0.0 if -hs * cx + hc * cy > 0 else 2.0
        o[O_BEARING], o[O_RANGE], o[O_WIDTH] = math.atan2(cy, cx), rng_, abs(gap[G_TB] - gap[G_TA])
        o[O_AXIS], o[O_SIGMA], o[O_WALLS] = axis, sigma, 1.0 if wall >= 0 else 0.0
        o[O_AX], o[O_AY], o[O_BX], o[O_BY] = ax, ay, bx, by
        o[O_BOUNDED], o[O_SUPPORT], o[O_DEPTH] = gap[G_BOUNDED], gap[G_NTHROUGH], gap[G_DEPTH]
        nf += 1
    # the best-supported of near duplicates stays (stable: ties keep the walk's order)
    kept = np.empty(nf, dtype=np.int64)
    nk = 0
    for i in np.argsort(-found[:nf, O_SUPPORT], kind="mergesort"):
        cx = 0.5 * (found[i, O_AX] + found[i, O_BX])
        cy = 0.5 * (found[i, O_AY] + found[i, O_BY])
        alone = True
        for q in range(nk):
            m = found[kept[q]]
            if math.hypot(cx - 0.5 * (m[O_AX] + m[O_BX]), cy - 0.5 * (m[O_AY] + m[O_BY])) <= merge:
                alone = False
                break
        if alone:
            kept[nk] = i
            nk += 1
    kept = kept[:nk]
    return found[kept[np.argsort(found[kept, O_RANGE], kind="mergesort")]]


_DEFAULT = OpeningsConfig()


def opening_records(result: EdgeResult, config: OpeningsConfig | dict | None = None) -> np.ndarray:
    """The openings of the scan behind ``result`` as an (n, ``OPENING_FIELDS``) array of ``O_*``
    records, nearest first: ``find_openings`` without building its objects."""
    cfg = _DEFAULT if config is None else build(OpeningsConfig, config, "OpeningsConfig")
    det = result.config
    cos_a, sin_a = beam_trig(result.angles)
    regions = np.ascontiguousarray(result.region_records)
    ranges = np.ascontiguousarray(result.ranges, dtype=np.float64)
    return openings_kernel(ranges, cos_a, sin_a, regions, cfg.as_array, det.range_min, det.range_max, result.heading)


def find_openings(result: EdgeResult, config: OpeningsConfig | dict | None = None) -> tuple[Opening, ...]:
    """The openings of the scan behind ``result`` (see the module docstring), nearest first."""
    # rows of Python floats, as the record holds them
    return tuple(
        Opening(
            bearing, rng, width, SIDES[int(side)], axis, sigma, walls > 0.0, (ax, ay), (bx, by), bounded > 0.0,
            int(support), (cross_x, cross_y), depth,
        )
        for bearing, rng, width, side, axis, sigma, walls, ax, ay, bx, by, bounded, support, cross_x, cross_y, depth
        in opening_records(result, config).tolist()
    )  # fmt: skip


def opening_record(opening: Opening) -> np.ndarray:
    """``opening`` as the ``O_*`` record ``opening_records`` gives for it (the inverse of ``find_openings``)."""
    o = np.empty(OPENING_FIELDS)
    o[O_BEARING], o[O_RANGE], o[O_WIDTH] = opening.bearing, opening.range, opening.width
    o[O_SIDE] = SIDES.index(opening.side)
    o[O_AXIS], o[O_SIGMA], o[O_WALLS] = opening.axis, opening.axis_sigma, float(opening.axis_from_walls)
    (o[O_AX], o[O_AY]), (o[O_BX], o[O_BY]) = opening.start, opening.end
    o[O_BOUNDED], o[O_SUPPORT] = float(opening.bounded), opening.support
    (o[O_CROSS_X], o[O_CROSS_Y]), o[O_DEPTH] = opening.axis_crossing, opening.depth
    return o


def plot_openings(
    result: EdgeResult,
    openings: tuple[Opening, ...],
    path: str | Path,
    title: str = "",
    remembered: tuple[Opening, ...] = (),
) -> None:
    """The scan's points, its edges and its openings (mouth, centre, axis with its uncertainty), to
    ``path``; those of ``openings`` also in ``remembered`` (an ``OpeningTracker``'s, not in this
    scan) are drawn dashed."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 6))
    pts = result.points
    ax.scatter(pts[:, 0], pts[:, 1], s=2, c="0.55", label="scan")
    for line, colour in ((result.left, "tab:green"), (result.right, "tab:red")):
        if line is not None:
            ax.plot([line.start[0], line.end[0]], [line.start[1], line.end[1]], color=colour, lw=2)
    colours = {Side.LEFT: "tab:blue", Side.AHEAD: "tab:purple", Side.RIGHT: "tab:orange"}
    for o in openings:
        col = colours[o.side]
        kept = o in remembered
        ax.plot([o.start[0], o.end[0]], [o.start[1], o.end[1]], "--" if kept else "-", color=col, lw=4, alpha=0.8)
        cx, cy = o.centre
        length = min(4.0, 0.6 * o.width + 1.0)
        for a, style in ((o.axis, "-"), (o.axis - o.axis_sigma, ":"), (o.axis + o.axis_sigma, ":")):
            ax.plot([cx, cx + length * math.cos(a)], [cy, cy + length * math.sin(a)], style, color=col, lw=1.5)
        ax.plot(cx, cy, "o", color=col, ms=6)
        kind = "walls" if o.axis_from_walls else "free space"
        label = f"{o.side}: {o.width:.1f} m at {o.range:.1f} m, axis from {kind}" + (", remembered" if kept else "")
        ax.plot([], [], "--" if kept else "-", color=col, lw=4, label=label)
    ax.plot(0, 0, "k^", ms=9, label="sensor")
    ax.set_aspect("equal")
    ax.set_xlabel("x, sensor frame (m)")
    ax.set_ylabel("y (m)")
    ax.set_title(title or f"{len(openings)} openings")
    ax.legend(loc="lower left", fontsize=7)
    fig.tight_layout()
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
