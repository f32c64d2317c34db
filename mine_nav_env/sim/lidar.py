"""A 2-D scanning lidar: exact ray-segment intersection plus a configurable noise model.

``scan(segments, pose, config, rng)`` is a pure function of the wall geometry, the sensor pose
and the generator. Each wall segment within range is rasterised into the beams its bearing span
covers, so the cost is about beams x depth (walls a beam crosses), not beams x segments.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from enum import StrEnum

import numba
import numpy as np

from mine_nav_common.options import build, enum_value, in_range, positive
from mine_nav_common.streams import normal as _normal
from mine_nav_common.streams import normal_from_bits as _normal_from_bits
from mine_nav_common.streams import normal_tail as _normal_tail
from mine_nav_common.streams import uniform as _uniform
from mine_nav_common.streams import xorshift as _xorshift


class LidarPreset(StrEnum):
    """Scanners used on loaders (datasheet values, see shared/reference/lhd_and_sensors.md)."""

    LMS111 = "lms111"
    LMS511 = "lms511"
    UTM30LX = "utm30lx"


@dataclass(frozen=True)
class LidarConfig:
    """Scanner geometry and noise; defaults are a SICK LMS111 (270 deg at 0.5 deg, 541 beams)."""

    fov_deg: float = 270.0
    """Field of view, deg, centred on the mount heading."""
    resolution_deg: float = 0.5
    """Angular step between beams, deg."""
    range_min: float = 0.05
    """Closest valid return, m."""
    range_max: float = 20.0
    """Farthest return, m; no return is reported as range_max."""
    rate_hz: float = 25.0
    """Scan rate, Hz (informational: the env scans once per control step)."""
    range_sigma: float = 0.012
    """Gaussian range noise (1 sigma), m; 0 turns it off."""
    dropout_prob: float = 0.0
    """Probability that a beam reports no return (range_max)."""
    dust_prob: float = 0.0
    """Probability that a beam returns from dust, at a uniform range in [range_min, true range]."""
    mount_x: float = 4.0
    """Sensor position on the front body, ahead of the articulation joint, m."""
    mount_y: float = 0.0
    """Sensor lateral offset on the front body (left positive), m."""
    mount_heading_deg: float = 0.0
    """Sensor heading relative to the front body, deg."""

    def __post_init__(self) -> None:
        positive(self, "resolution_deg", "range_max", "rate_hz", "range_min")
        positive(self, "range_sigma", allow_zero=True)
        in_range(self, "fov_deg", 1.0, 360.0)
        in_range(self, "dropout_prob", 0.0, 1.0)
        in_range(self, "dust_prob", 0.0, 1.0)
        for name in ("mount_x", "mount_y", "mount_heading_deg"):
            if not math.isfinite(getattr(self, name)):
                raise ValueError(f"LidarConfig.{name} must be finite")
        if self.range_min >= self.range_max:
            raise ValueError("LidarConfig.range_min must be < range_max")

    @property
    def mount(self) -> np.ndarray:
        """(mount_x m, mount_y m, mount heading rad): the sensor's pose on the front body."""
        return np.array([self.mount_x, self.mount_y, math.radians(self.mount_heading_deg)])

    @classmethod
    def preset(cls, name: str | LidarPreset, **overrides: object) -> LidarConfig:
        """A datasheet preset, with optional field overrides."""
        preset = enum_value(LidarPreset, name, "LidarConfig.preset")
        base = _PRESETS[preset]
        return build(cls, {**base, **overrides}, "LidarConfig")

    @property
    def n_beams(self) -> int:
        """Number of beams: fov / resolution + 1 (one fewer for a full circle)."""
        n = round(self.fov_deg / self.resolution_deg)
        return n if self.fov_deg >= 360.0 else n + 1

    @property
    def angles(self) -> np.ndarray:
        """Beam bearings in the sensor frame, rad, ascending (counter-clockwise)."""
        a0 = -math.radians(self.fov_deg) / 2.0
        return a0 + math.radians(self.resolution_deg) * np.arange(self.n_beams)

    @functools.cached_property
    def direction_table(self) -> tuple[np.ndarray, np.ndarray]:
        """Cosines and sines of the beam bearings (cached)."""
        return np.cos(self.angles), np.sin(self.angles)

    @property
    def angle_min(self) -> float:
        """Bearing of the first beam, rad."""
        return -math.radians(self.fov_deg) / 2.0

    @property
    def angle_increment(self) -> float:
        """Angular step, rad."""
        return math.radians(self.resolution_deg)


_PRESETS: dict[LidarPreset, dict[str, object]] = {
    LidarPreset.LMS111: dict(fov_deg=270.0, resolution_deg=0.5, rate_hz=25.0, range_max=20.0, range_sigma=0.012),
    LidarPreset.LMS511: dict(fov_deg=190.0, resolution_deg=0.5, rate_hz=25.0, range_max=80.0, range_sigma=0.008),
    LidarPreset.UTM30LX: dict(
        fov_deg=270.0, resolution_deg=0.25, rate_hz=40.0, range_min=0.1, range_max=30.0, range_sigma=0.03
    ),
}


@numba.njit(cache=True, inline="always")
def _fast_atan2(y: float, x: float) -> float:
    """atan2 to within 2e-5 rad (minimax polynomial); only used to bound which beams a segment spans."""
    ax, ay = abs(x), abs(y)
    mx = max(ax, ay)
    if mx == 0.0:
        return 0.0
    a = min(ax, ay) / mx
    s = a * a
    r = a * (0.99997726 + s * (-0.33262347 + s * (0.19354346 + s * (-0.11643287 + s * (0.05265332 - s * 0.01172120)))))
    if ay > ax:
        r = 0.5 * math.pi - r
    if x < 0.0:
        r = math.pi - r
    return -r if y < 0.0 else r


@numba.njit(cache=True, error_model="numpy")
def _raycast(segs, sx, sy, sth, angle_min, angle_inc, cos_tab, sin_tab, range_max, out, hit):
    """Fill ``out`` with the exact nearest hit per beam (range_max if none) and ``hit`` with the segment."""
    pi, two_pi = math.pi, 2.0 * math.pi
    n_beams = out.shape[0]
    inv_inc = 1.0 / angle_inc
    for k in range(n_beams):
        out[k] = range_max
        hit[k] = -1
    c, s = math.cos(sth), math.sin(sth)
    last = -2  # the last segment whose end bearing b_ang was computed
    b_ang = 0.0
    for j in range(segs.shape[0]):
        # segment end points in the sensor frame
        dx1, dy1 = segs[j, 0] - sx, segs[j, 1] - sy
        dx2, dy2 = segs[j, 2] - sx, segs[j, 3] - sy
        ax, ay = c * dx1 + s * dy1, -s * dx1 + c * dy1
        bx, by = c * dx2 + s * dy2, -s * dx2 + c * dy2
        # cull segments whose bounding box lies beyond range; hits past range_max fail below anyway
        if (
            min(ax, bx) >= range_max
            or max(ax, bx) <= -range_max
            or min(ay, by) >= range_max
            or max(ay, by) <= -range_max
        ):
            continue
        # consecutive segments of a polyline share a vertex: reuse its bearing
        if last == j - 1 and segs[j, 0] == segs[last, 2] and segs[j, 1] == segs[last, 3]:
            a_ang = b_ang
        else:
            a_ang = _fast_atan2(ay, ax)
        b_ang = _fast_atan2(by, bx)
        last = j
        span = b_ang - a_ang  # signed bearing sweep a -> b, in (-pi, pi]
        if span > pi:
            span -= two_pi
        elif span < -pi:
            span += two_pi
        rel = (a_ang if span >= 0.0 else b_ang) - angle_min
        if rel < 0.0:
            rel += two_pi
        width = abs(span)
        ex, ey = bx - ax, by - ay
        cross = ax * ey - ay * ex
        for wrap in range(2):
            if wrap == 1 and rel + width + 1e-4 < two_pi:
                break  # the span does not wrap past 2 pi onto the first beams
            r0 = rel - wrap * two_pi
            # the slack covers the approximate bearings; the u test below is exact
            i0 = math.ceil((r0 - 1e-4) * inv_inc)
            i1 = math.floor((r0 + width + 1e-4) * inv_inc)
            if i1 < 0 or i0 >= n_beams:
                continue
            for k in range(max(i0, 0), min(i1, n_beams - 1) + 1):
                dxr, dyr = cos_tab[k], sin_tab[k]
                den = dxr * ey - dyr * ex
                if den == 0.0:
                    continue
                inv = 1.0 / den
                u = (dyr * ax - dxr * ay) * inv  # position along the segment, 0..1
                if u < -1e-9 or u > 1.0 + 1e-9:  # tolerance: a beam through a joint of two segments must hit
                    continue
                r = cross * inv
                if 0.0 < r < out[k]:
                    out[k] = r
                    hit[k] = j
    return out


def raycast(
    segments: np.ndarray, x: float, y: float, heading: float, config: LidarConfig
) -> tuple[np.ndarray, np.ndarray]:
    """Noise-free ranges (m) and hit segment indices (-1: none) for a sensor at (x, y, heading)."""
    cos_tab, sin_tab = config.direction_table
    out = np.empty(cos_tab.shape[0])
    hit = np.empty(cos_tab.shape[0], dtype=np.int64)
    _raycast(
        segments, x, y, heading, config.angle_min, config.angle_increment, cos_tab, sin_tab, config.range_max, out, hit
    )
    return out, hit


@numba.njit(cache=True)
def _noise(ranges, seed, sigma, dust_p, drop_p, rmin, rmax):
    state = np.empty(1, dtype=np.uint64)
    state[0] = np.uint64(seed) | np.uint64(1)
    if sigma > 0.0 and dust_p == 0.0 and drop_p == 0.0:
        # the default model, Gaussian noise only: the state stays in a register (measured faster)
        x = state[0]
        for k in range(ranges.shape[0]):
            r = ranges[k]
            if r < rmax:
                x, bits = _xorshift(x)
                z, tail = _normal_from_bits(bits)
                if tail != 0.0:
                    state[0] = x
                    z = tail * _normal_tail(state)
                    x = state[0]
                r += sigma * z
            ranges[k] = min(rmax, max(rmin, r))
        return
    for k in range(ranges.shape[0]):
        r = ranges[k]
        if sigma > 0.0 and r < rmax:
            r += sigma * _normal(state)
        if dust_p > 0.0 and _uniform(state) < dust_p:
            r = rmin + _uniform(state) * (min(r, rmax) - rmin)
        if drop_p > 0.0 and _uniform(state) < drop_p:
            r = rmax
        ranges[k] = min(rmax, max(rmin, r))


def noise_seed(rng: np.random.Generator | int) -> int:
    """One raw 64-bit draw from the generator (cheaper than Generator.integers), or the int."""
    return rng.bit_generator.random_raw() >> 1 if isinstance(rng, np.random.Generator) else int(rng)


def apply_noise(ranges: np.ndarray, config: LidarConfig, rng: np.random.Generator | int) -> np.ndarray:
    """Add Gaussian range noise, dust returns and dropouts in place.

    The noise stream is seeded by one draw from ``rng`` (or by ``rng`` itself when it is an int),
    so a scan is a deterministic function of the generator's state.
    """
    seed = noise_seed(rng)
    _noise(ranges, seed, config.range_sigma, config.dust_prob, config.dropout_prob, config.range_min, config.range_max)
    return ranges


@numba.njit(cache=True)
def _scan(segs, sx, sy, sth, angle_min, angle_inc, cos_tab, sin_tab, rmin, rmax, sigma, dust_p, drop_p, seed, out, hit):
    _raycast(segs, sx, sy, sth, angle_min, angle_inc, cos_tab, sin_tab, rmax, out, hit)
    _noise(out, seed, sigma, dust_p, drop_p, rmin, rmax)


def scan(
    segments: np.ndarray, pose: tuple[float, float, float], config: LidarConfig, rng: np.random.Generator | int | None
) -> np.ndarray:
    """One scan from the sensor pose (x, y, heading) in the world frame: ranges in metres.

    ``rng`` draws the noise (one raw 64-bit draw seeds the scan's noise stream); ``None`` gives
    the noise-free scan.
    """
    if rng is None:
        return raycast(segments, pose[0], pose[1], pose[2], config)[0]
    seed = noise_seed(rng)
    cos_tab, sin_tab = config.direction_table
    n = cos_tab.shape[0]
    out = np.empty(n)
    c = config
    _scan(
        segments, pose[0], pose[1], pose[2], c.angle_min, c.angle_increment, cos_tab, sin_tab,
        c.range_min, c.range_max, c.range_sigma, c.dust_prob, c.dropout_prob, seed, out, np.empty(n, dtype=np.int64),
    )  # fmt: skip
    return out
