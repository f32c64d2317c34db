import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy import stats

from mine_nav_env.sim.geometry import polylines_to_segments
from mine_nav_env.sim.lidar import LidarConfig, LidarPreset, apply_noise, raycast, scan


def _single_wall(x: float) -> np.ndarray:
    """A wall along y at x = const, made of many short segments (so beams cross segment joints)."""
    ys = np.linspace(-100, 100, 401)
    return polylines_to_segments([np.column_stack([np.full_like(ys, x), ys])])


@given(
    distance=st.floats(0.5, 15.0),
    yaw=st.floats(-1.2, 1.2),
    sy=st.floats(-3.0, 3.0),
)
@settings(max_examples=60, deadline=None)
def test_range_to_wall_matches_analytic_within_1mm(distance: float, yaw: float, sy: float) -> None:
    cfg = LidarConfig(range_sigma=0.0)
    segs = _single_wall(distance)
    ranges, hit = raycast(segs, 0.0, sy, yaw, cfg)
    world = cfg.angles + yaw
    c = np.cos(world)
    with np.errstate(divide="ignore"):
        expected = np.where(c > 1e-12, distance / c, np.inf)
    expected = np.where(expected < cfg.range_max, expected, cfg.range_max)
    assert np.max(np.abs(ranges - expected)) < 1e-3
    assert ((hit >= 0) == (expected < cfg.range_max)).all()


def _brute_force(
    segs: np.ndarray, x: float, y: float, heading: float, cfg: LidarConfig
) -> tuple[np.ndarray, np.ndarray]:
    """Every beam against every segment, in numpy: the nearest hit per beam or range_max, and
    which beams pass within rounding of a segment's end (where either answer is right)."""
    a = cfg.angles + heading
    d = np.stack([np.cos(a), np.sin(a)], axis=1)[:, None, :]
    p = segs[None, :, :2] - [x, y]
    e = segs[None, :, 2:] - segs[None, :, :2]
    den = d[..., 0] * e[..., 1] - d[..., 1] * e[..., 0]
    with np.errstate(divide="ignore", invalid="ignore"):
        t = (p[..., 0] * e[..., 1] - p[..., 1] * e[..., 0]) / den
        u = (p[..., 0] * d[..., 1] - p[..., 1] * d[..., 0]) / den
    ok = (den != 0) & (u >= 0) & (u <= 1) & (t > 0) & (t < cfg.range_max)
    grazing = ((np.abs(u) < 1e-6) | (np.abs(u - 1) < 1e-6) | (np.abs(t - cfg.range_max) < 1e-6)).any(axis=1)
    return np.where(ok, t, cfg.range_max).min(axis=1), grazing


@given(
    seed=st.integers(0, 2**31),
    fov=st.sampled_from([270.0, 360.0, 190.0]),
    resolution=st.sampled_from([0.5, 0.25, 0.37, 1.3]),
    heading=st.floats(-4.0, 4.0),
    chained=st.booleans(),
)
@settings(max_examples=80, deadline=None)
def test_raycast_matches_brute_force(seed: int, fov: float, resolution: float, heading: float, chained: bool) -> None:
    """Random walls (loose segments or polylines sharing vertices) around a random pose."""
    rng = np.random.default_rng(seed)
    if chained:
        segs = polylines_to_segments([np.cumsum(rng.uniform(-3, 3, (30, 2)), axis=0) for _ in range(4)])
    else:
        a = rng.uniform(-25, 25, (80, 2))
        segs = np.hstack([a, a + rng.uniform(-6, 6, (80, 2))])
    cfg = LidarConfig(fov_deg=fov, resolution_deg=resolution, range_sigma=0.0)
    x, y = rng.uniform(-5, 5, 2)
    ranges, hit = raycast(segs, x, y, heading, cfg)
    expected, grazing = _brute_force(segs, x, y, heading, cfg)
    close = np.isclose(ranges, expected, rtol=0, atol=1e-9)
    assert (close | grazing).all(), np.flatnonzero(~close)
    assert ((hit >= 0) == (ranges < cfg.range_max)).all()


def test_out_of_range_wall_gives_range_max_and_no_hit() -> None:
    cfg = LidarConfig()
    ranges, hit = raycast(_single_wall(25.0), 0.0, 0.0, 0.0, cfg)
    assert np.all(ranges == cfg.range_max) and np.all(hit == -1)


def test_occlusion_nearest_wall_wins() -> None:
    cfg = LidarConfig(fov_deg=10.0, resolution_deg=1.0)
    segs = np.vstack([_single_wall(8.0), _single_wall(3.0)])
    ranges, _ = raycast(segs, 0.0, 0.0, 0.0, cfg)
    np.testing.assert_allclose(ranges, 3.0 / np.cos(cfg.angles), atol=1e-9)


def test_full_circle_scanner_sees_wall_behind() -> None:
    cfg = LidarConfig(fov_deg=360.0, resolution_deg=1.0)
    assert cfg.n_beams == 360
    ranges, _ = raycast(_single_wall(-4.0), 0.0, 0.0, 0.0, cfg)
    back = np.argmin(np.abs(np.abs(cfg.angles) - math.pi))
    assert ranges[back] == pytest.approx(4.0, abs=1e-9)


def test_presets_match_datasheets() -> None:
    assert LidarConfig().n_beams == 541
    lms511 = LidarConfig.preset("lms511")
    assert (lms511.fov_deg, lms511.range_max, lms511.range_sigma) == (190.0, 80.0, 0.008)
    utm = LidarConfig.preset(LidarPreset.UTM30LX)
    assert utm.n_beams == 1081 and utm.range_max == 30.0
    with pytest.raises(ValueError, match="valid options"):
        LidarConfig.preset("velodyne")
    with pytest.raises(ValueError, match="unknown option"):
        LidarConfig.preset("lms111", beams=3)


def test_noise_statistics_and_determinism() -> None:
    cfg = LidarConfig(range_sigma=0.05)
    segs = _single_wall(5.0)
    clean, _ = raycast(segs, 0.0, 0.0, 0.0, cfg)
    a = scan(segs, (0.0, 0.0, 0.0), cfg, np.random.default_rng(7))
    b = scan(segs, (0.0, 0.0, 0.0), cfg, np.random.default_rng(7))
    np.testing.assert_array_equal(a, b)
    hit = clean < cfg.range_max
    err = (a - clean)[hit]
    assert abs(err.mean()) < 0.01 and 0.04 < err.std() < 0.06
    assert np.all(a[~hit] == cfg.range_max)  # no return stays no return


def test_range_noise_is_gaussian_into_the_tails() -> None:
    """The table-based normal draws: moments, a KS test, and the tail mass beyond 2, 3 and 4 sigma."""
    clean = np.full(2_000_000, 5.0)
    err = (apply_noise(clean.copy(), LidarConfig(range_sigma=1.0, range_max=100.0), 3) - 5.0) / 1.0
    assert abs(err.mean()) < 0.003 and abs(err.std() - 1.0) < 0.003
    assert abs(stats.skew(err)) < 0.01 and abs(stats.kurtosis(err)) < 0.02
    assert stats.kstest(err[:200_000], "norm").pvalue > 0.01
    for z in (2.0, 3.0, 4.0):
        expected = 2 * stats.norm.sf(z)
        assert np.mean(np.abs(err) > z) == pytest.approx(expected, rel=5 * math.sqrt(1 / (expected * len(err))))


def test_dropouts_and_dust() -> None:
    segs = _single_wall(5.0)
    clean, _ = raycast(segs, 0.0, 0.0, 0.0, LidarConfig())
    hit = clean < 20.0
    drop = apply_noise(clean.copy(), LidarConfig(range_sigma=0.0, dropout_prob=0.3), 1)
    frac = np.mean(drop[hit] == 20.0)
    assert 0.2 < frac < 0.4
    dust = apply_noise(clean.copy(), LidarConfig(range_sigma=0.0, dust_prob=0.2), 2)
    short = dust[hit] < clean[hit] - 1e-9
    assert 0.12 < short.mean() < 0.28
    assert np.all(dust >= 0.05)


@pytest.mark.parametrize(
    ("bad", "message"),
    [
        (dict(fov_deg=0.0), r"fov_deg must lie in \[1.0, 360.0\]"),
        (dict(resolution_deg=-1.0), "resolution_deg must be a finite number > 0"),
        (dict(range_max=math.inf), "range_max must be a finite number > 0"),
        (dict(dust_prob=1.5), r"dust_prob must lie in \[0.0, 1.0\]"),
        (dict(range_min=30.0), "range_min must be < range_max"),
    ],
)
def test_bad_lidar_config_raises(bad: dict, message: str) -> None:
    with pytest.raises(ValueError, match=message):
        LidarConfig(**bad)
