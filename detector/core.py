"""Public API of the roadway edge detector: ``detect``, ``detect_scan``, ``detect_batch``."""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property

import numba
import numpy as np

from mine_nav_common.options import build

from . import _kernel as K
from .config import DetectorConfig

SeedLike = np.random.Generator | int | None


@dataclass(frozen=True)
class WallLine:
    """A detected roadway edge in the sensor frame."""

    distance: float
    """Perpendicular distance from the sensor origin to the line, m (>= 0)."""
    angle: float
    """Line direction in the sensor frame, rad in (-pi/2, pi/2]."""
    start: tuple[float, float]
    """One end of the inliers' extent on the line, m."""
    end: tuple[float, float]
    """The other end, m."""
    n_inliers: int
    inlier_ratio: float
    """Inliers / points merged for this side."""
    rms: float
    """RMS of the inliers' perpendicular residuals, m."""
    covariance: np.ndarray
    """2x2 covariance of (distance m, angle rad) from the least-squares refit."""
    free_ahead: float = math.nan
    """How far ahead of the sensor the edge runs without a gap, m (final edges only)."""

    @property
    def length(self) -> float:
        """Length of the inliers' extent, m."""
        return math.dist(self.start, self.end)

    @classmethod
    def _from_record(cls, rec: np.ndarray) -> WallLine | None:
        if rec[K.L_VALID] <= 0:
            return None
        cov = np.array([[rec[K.L_VDD], rec[K.L_VDA]], [rec[K.L_VDA], rec[K.L_VAA]]])
        return cls(
            float(rec[K.L_DIST]),
            float(rec[K.L_ANGLE]),
            (float(rec[K.L_X0]), float(rec[K.L_Y0])),
            (float(rec[K.L_X1]), float(rec[K.L_Y1])),
            int(rec[K.L_NINL]),
            float(rec[K.L_RATIO]),
            float(rec[K.L_RMS]),
            cov,
            float(rec[K.L_AHEAD]),
        )


@dataclass(frozen=True)
class Region:
    """A low-curvature run of the scan and the RANSAC line fitted to it (if any)."""

    start: int
    """Index of the region's first beam in the scan."""
    end: int
    """Index of its last beam (inclusive)."""
    status: str
    """'left', 'right' (kept and merged), 'bad_heading', 'bad_distance', 'disagrees' (with its side's
    dominant line: not merged) or 'no_line'."""
    line: WallLine | None


_STATUS = {
    K.NO_LINE: "no_line",
    K.BAD_HEADING: "bad_heading",
    K.BAD_DISTANCE: "bad_distance",
    K.LEFT: "left",
    K.RIGHT: "right",
    K.DISAGREES: "disagrees",
}


@dataclass(frozen=True)
class Metrics:
    """The paper's figures for one scan, as fractions in [0, 1] (the paper prints percent).

    parallelism = 1 - |theta_L - theta_R| / (pi/2); heading_fit = 1 - mean(|theta_L - psi|,
    |theta_R - psi|) / (pi/2); inlier_share = final inliers / points of the regions that survived
    the filter (the inliers of the kept region lines, merged per side); reliability = their mean. With one side missing, parallelism and heading_fit use
    the side present (parallelism against the heading) and ``one_sided`` is set; with none, all 0.
    """

    parallelism: float
    heading_fit: float
    inlier_share: float
    reliability: float
    one_sided: bool
    no_edges: bool


def _angle_diff(a: float, b: float) -> float:
    """|a - b| for line directions (mod pi), in [0, pi/2]."""
    d = (a - b) % math.pi
    return min(d, math.pi - d)


@dataclass(frozen=True, eq=False)
class EdgeResult:
    """The detector's output for one scan. ``left``/``right`` are ``None`` when not found."""

    lines: np.ndarray
    """(2, 15) raw line records, left then right (see ``detector._kernel``)."""
    region_records: np.ndarray
    labels: np.ndarray
    """Region index of each beam, -1 for invalid returns and break points."""
    ranges: np.ndarray
    angles: np.ndarray
    heading: float
    n_valid: int
    config: DetectorConfig

    @property
    def range_scale(self) -> float:
        """Distance normalisation of ``features``: the config's range_max, m."""
        return self.config.range_max

    @cached_property
    def valid(self) -> np.ndarray:
        """Mask of the returns the detector used (finite, inside the range limits)."""
        return _valid(self.ranges, self.angles, self.config)

    @cached_property
    def points(self) -> np.ndarray:
        """(n, 2) scan points in the sensor frame, m (NaN for invalid returns)."""
        with np.errstate(invalid="ignore"):
            pts = np.column_stack([self.ranges * np.cos(self.angles), self.ranges * np.sin(self.angles)])
        pts[~self.valid] = np.nan
        return pts

    @cached_property
    def left(self) -> WallLine | None:
        return WallLine._from_record(self.lines[0])

    @cached_property
    def right(self) -> WallLine | None:
        return WallLine._from_record(self.lines[1])

    @cached_property
    def regions(self) -> list[Region]:
        return [
            Region(int(r[K.R_START]), int(r[K.R_END]), _STATUS[int(r[K.R_STATUS])], WallLine._from_record(r[3:]))
            for r in self.region_records
        ]

    @property
    def width(self) -> float:
        """Roadway width d_L + d_R, m (NaN unless both edges are found)."""
        if self.left is None or self.right is None:
            return math.nan
        return self.left.distance + self.right.distance

    @property
    def centre_offset(self) -> float:
        """Roadway centre relative to the sensor across the heading, left positive, m (NaN unless both)."""
        if self.left is None or self.right is None:
            return math.nan
        return 0.5 * (self.left.distance - self.right.distance)

    @property
    def centre_heading(self) -> float:
        """Direction of the roadway centre line relative to the heading, rad (NaN unless both)."""
        if self.left is None or self.right is None:
            return math.nan
        rel = [((ln.angle - self.heading + math.pi / 2) % math.pi) - math.pi / 2 for ln in (self.left, self.right)]
        return 0.5 * (rel[0] + rel[1])

    @cached_property
    def metrics(self) -> Metrics:
        sides = [ln for ln in (self.left, self.right) if ln is not None]
        if not sides:
            return Metrics(0.0, 0.0, 0.0, 0.0, False, True)
        kept = {0: self.left, 1: self.right}
        n_final = sum(ln.n_inliers for ln in sides)
        n_pts = sum(int(self.lines[s, K.L_NPTS]) for s in (0, 1) if kept[s] is not None)
        share = n_final / n_pts if n_pts else 0.0
        fits = [1.0 - _angle_diff(ln.angle, self.heading) / (math.pi / 2) for ln in sides]
        heading_fit = float(np.mean(fits))
        if len(sides) == 2:
            parallel = 1.0 - _angle_diff(sides[0].angle, sides[1].angle) / (math.pi / 2)
        else:
            parallel = fits[0]
        return Metrics(parallel, heading_fit, share, (parallel + heading_fit + share) / 3.0, len(sides) == 1, False)

    def features(self) -> np.ndarray:
        """Fixed-length float32 vector used by the ``edges`` observation, laid out as ``FEATURES``.

        s = ``range_scale`` (the config's range_max); angles are relative to the heading;
        ``*_free_ahead`` is how far ahead of the sensor the edge runs without a gap (a junction
        mouth on that side shows as a small value). Each value is clipped to its field's range.
        A missing side's entries are 0; width, centre offset and centre heading are 0 unless
        both sides are found.
        """
        out = np.empty(K.N_FEATURES)
        K.features_kernel(self.lines, self.heading, self.range_scale, out)
        return out.astype(np.float32)


_MASK63 = (1 << 63) - 1


def _seed(rng: SeedLike) -> int:
    """A 63-bit RANSAC seed: drawn from a Generator, mixed from an int (splitmix64), fixed for None."""
    if rng is None:
        rng = 0
    if isinstance(rng, np.random.Generator):
        return (rng.bit_generator.random_raw() >> 1) | 1  # one raw draw: cheaper than integers()
    if isinstance(rng, (int, np.integer)) and not isinstance(rng, bool):
        z = (int(rng) + 0x9E3779B97F4A7C15) & 0xFFFFFFFFFFFFFFFF
        z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) & 0xFFFFFFFFFFFFFFFF
        z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & 0xFFFFFFFFFFFFFFFF
        return ((z ^ (z >> 31)) & _MASK63) | 1
    raise TypeError(f"rng must be a numpy Generator, an int seed or None, got {type(rng).__name__}")


@numba.njit(cache=True)
def _same(a: np.ndarray, b: np.ndarray) -> bool:
    # np.array_equal allocates a mask and costs more than the rest of a cached lookup
    if a.shape[0] != b.shape[0]:
        return False
    for i in range(a.shape[0]):
        if a[i] != b[i]:
            return False
    return True


class _TrigCache:
    """Cosines and sines of the last beam-angle array seen (scans of one sensor share them)."""

    def __init__(self) -> None:
        self.angles = np.empty(0)
        self.cos = self.sin = np.empty(0)

    def __call__(self, angles: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        if not _same(angles, self.angles):
            self.angles = angles.copy()
            self.cos, self.sin = np.cos(angles), np.sin(angles)
        return self.cos, self.sin


beam_trig = _TrigCache()
"""(cos, sin) of a beam-angle array, cached for the last array seen: the edge detector's and the
openings finder's one cache."""
_DEFAULT = DetectorConfig()


def _config(config: DetectorConfig | dict | None) -> DetectorConfig:
    return _DEFAULT if config is None else build(DetectorConfig, config, "DetectorConfig")


def _check_scan(ranges: object, angles: object) -> tuple[np.ndarray, np.ndarray]:
    r = np.asarray(ranges, dtype=np.float64)
    a = np.asarray(angles, dtype=np.float64)
    if r.ndim != 1 or a.ndim != 1:
        raise ValueError(f"ranges and angles must be 1-D arrays, got shapes {r.shape} and {a.shape}")
    if r.shape != a.shape:
        raise ValueError(f"ranges and angles must have the same length, got {r.shape[0]} and {a.shape[0]}")
    return np.ascontiguousarray(r), np.ascontiguousarray(a)


def _check_heading(heading: float) -> float:
    h = float(heading)
    if not math.isfinite(h):
        raise ValueError(f"heading must be finite, got {heading!r}")
    return h


class EdgeDetector:
    """A detector bound to one sensor's beam angles: trigonometry and buffers are set up once.

    ``detect`` and the module-level function give the same results; ``features`` is the
    allocation-light path the environment uses every step.
    """

    def __init__(self, angles: np.ndarray, config: DetectorConfig | dict | None = None) -> None:
        a = np.asarray(angles, dtype=np.float64)
        if a.ndim != 1:
            raise ValueError(f"angles must be a 1-D array, got shape {a.shape}")
        self.angles = a.copy()
        self.angles.setflags(write=False)
        self.config = _config(config)
        self._cos, self._sin = np.cos(self.angles), np.sin(self.angles)
        self._lines = np.empty((2, K.LINE_FIELDS))
        self._regions = np.empty((a.shape[0] // self.config.min_region_points + 1, K.REGION_FIELDS))
        self._labels = np.empty(a.shape[0], dtype=np.int64)
        self._features = np.empty(K.N_FEATURES)

    def _checked(self, ranges: np.ndarray) -> np.ndarray:
        r = np.asarray(ranges, dtype=np.float64)
        if r.shape != self.angles.shape:
            raise ValueError(f"ranges must have shape {self.angles.shape}, got {r.shape}")
        return r

    def _run(self, ranges: np.ndarray, heading: float, rng: SeedLike) -> tuple[int, int]:
        h = _check_heading(heading)
        return K.detect_kernel(
            self._checked(ranges), self._cos, self._sin, h, self.config.as_array, _seed(rng),
            self._lines, self._regions, self._labels,
        )  # fmt: skip

    def detect(self, ranges: np.ndarray, *, heading: float = 0.0, rng: SeedLike = None) -> EdgeResult:
        """Full result for one scan (see :func:`detect`)."""
        nreg, nv = self._run(ranges, heading, rng)
        r = np.array(ranges, dtype=np.float64)
        return EdgeResult(
            self._lines.copy(),
            self._regions[:nreg].copy(),
            self._labels.copy(),
            r,
            self.angles,
            float(heading),
            nv,
            self.config,
        )

    def features(self, ranges: np.ndarray, *, heading: float = 0.0, rng: SeedLike = None) -> np.ndarray:
        """Only the feature vector (float64 view of an internal buffer, overwritten by the next call)."""
        self._run(ranges, heading, rng)
        K.features_kernel(self._lines, float(heading), self.config.range_max, self._features)
        return self._features

    @property
    def last_lines(self) -> np.ndarray:
        """Line records (2, 15) of the last call."""
        return self._lines


def detect(
    ranges: np.ndarray,
    angles: np.ndarray,
    *,
    heading: float = 0.0,
    config: DetectorConfig | dict | None = None,
    rng: SeedLike = None,
) -> EdgeResult:
    """Detect the left and right roadway edges in one 2-D scan.

    ``ranges`` (m) and ``angles`` (rad) are 1-D arrays in the sensor frame; ``heading`` is the
    vehicle heading in the sensor frame (0 when the scanner looks forward). ``rng`` (a Generator,
    an int seed, or None for a fixed seed) drives RANSAC: same inputs and seed, same output.
    """
    r, a = _check_scan(ranges, angles)
    h = _check_heading(heading)
    cfg = _config(config)
    lines = np.empty((2, K.LINE_FIELDS))
    regions = np.empty((r.shape[0] // cfg.min_region_points + 1, K.REGION_FIELDS))
    labels = np.empty(r.shape[0], dtype=np.int64)
    cos_a, sin_a = beam_trig(a)
    nreg, nv = K.detect_kernel(r, cos_a, sin_a, h, cfg.as_array, _seed(rng), lines, regions, labels)
    return EdgeResult(lines, regions[:nreg], labels, r, a, h, nv, cfg)


def _valid(r: np.ndarray, a: np.ndarray, cfg: DetectorConfig) -> np.ndarray:
    with np.errstate(invalid="ignore"):
        return np.isfinite(r) & np.isfinite(a) & (r > cfg.range_min) & (r < cfg.range_max)


def detect_scan(
    ranges: np.ndarray,
    angle_min: float,
    angle_increment: float,
    *,
    range_min: float | None = None,
    range_max: float | None = None,
    heading: float = 0.0,
    config: DetectorConfig | dict | None = None,
    rng: SeedLike = None,
) -> EdgeResult:
    """ROS ``sensor_msgs/LaserScan`` style call: beam i is at angle_min + i * angle_increment.

    ``range_min``/``range_max``, when given (as in the message), override the config's.
    """
    import dataclasses

    r = np.asarray(ranges, dtype=np.float64)
    if r.ndim != 1:
        raise ValueError(f"ranges must be a 1-D array, got shape {r.shape}")
    for name, v in (("angle_min", angle_min), ("angle_increment", angle_increment)):
        if not math.isfinite(float(v)):
            raise ValueError(f"{name} must be finite, got {v!r}")
    cfg = _config(config)
    overrides = {k: float(v) for k, v in (("range_min", range_min), ("range_max", range_max)) if v is not None}
    if overrides:
        cfg = dataclasses.replace(cfg, **overrides)
    angles = float(angle_min) + float(angle_increment) * np.arange(r.shape[0])
    return detect(r, angles, heading=heading, config=cfg, rng=rng)


@dataclass(frozen=True, eq=False)
class BatchResult:
    """Detector output for a batch of scans: raw records plus per-scan ``EdgeResult`` on demand.

    Item ``b`` equals ``detect(ranges[b], angles[b], heading=headings[b], rng=int(seeds[b]))``.
    """

    lines: np.ndarray
    """(B, 2, 15) line records."""
    counts: np.ndarray
    """(B, 2): number of regions, number of valid points."""
    seeds: np.ndarray
    """(B,) the int RANSAC seed of each scan."""
    regions: np.ndarray
    labels: np.ndarray
    ranges: np.ndarray
    angles: np.ndarray
    headings: np.ndarray
    config: DetectorConfig

    @property
    def range_scale(self) -> float:
        return self.config.range_max

    def __len__(self) -> int:
        return self.lines.shape[0]

    def __getitem__(self, b: int) -> EdgeResult:
        nreg = int(self.counts[b, 0])
        return EdgeResult(
            self.lines[b],
            self.regions[b, :nreg],
            self.labels[b],
            self.ranges[b],
            self.angles[b],
            float(self.headings[b]),
            int(self.counts[b, 1]),
            self.config,
        )

    def features(self) -> np.ndarray:
        """(B, ``FEATURES.size``) float32 feature vectors (layout ``FEATURES``)."""
        out = np.empty((len(self), K.N_FEATURES))
        for b in range(len(self)):
            K.features_kernel(self.lines[b], self.headings[b], self.range_scale, out[b])
        return out.astype(np.float32)


def detect_batch(
    ranges: np.ndarray,
    angles: np.ndarray,
    *,
    heading: float | np.ndarray = 0.0,
    config: DetectorConfig | dict | None = None,
    rng: SeedLike = None,
) -> BatchResult:
    """``detect`` over many scans at once: ``ranges`` (B, n); ``angles`` (n,) or (B, n).

    Each scan gets its own int RANSAC seed drawn from ``rng`` (``BatchResult.seeds``): item b
    equals ``detect`` on scan b with ``rng=int(seeds[b])``.
    """
    r = np.ascontiguousarray(np.asarray(ranges, dtype=np.float64))
    if r.ndim != 2:
        raise ValueError(f"ranges must be a 2-D array (scans, beams), got shape {r.shape}")
    a = np.asarray(angles, dtype=np.float64)
    if a.ndim == 1:
        a = np.broadcast_to(a, r.shape)
    if a.shape != r.shape:
        raise ValueError(f"angles must have shape ({r.shape[1]},) or {r.shape}, got {a.shape}")
    h = np.broadcast_to(np.asarray(heading, dtype=np.float64), (r.shape[0],)).copy()
    if not np.isfinite(h).all():
        raise ValueError("heading must be finite")
    cfg = _config(config)
    gen = rng if isinstance(rng, np.random.Generator) else np.random.default_rng(_seed(rng))
    seeds = gen.integers(1, 2**63 - 1, size=r.shape[0], dtype=np.int64)
    states = np.array([_seed(int(v)) for v in seeds], dtype=np.int64)  # as detect(rng=int) mixes them
    B, n = r.shape
    lines = np.empty((B, 2, K.LINE_FIELDS))
    regions = np.empty((B, n // cfg.min_region_points + 1, K.REGION_FIELDS))
    labels = np.empty((B, n), dtype=np.int64)
    counts = np.empty((B, 2), dtype=np.int64)
    K.batch_kernel(r, np.cos(a), np.sin(a), h, cfg.as_array, states, lines, regions, labels, counts)
    return BatchResult(lines, counts, seeds, regions, labels, r, a, h, cfg)
