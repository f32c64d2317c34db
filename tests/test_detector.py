import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from detector import DetectorConfig, EdgeDetector, EdgeTracker, TrackingConfig, detect, detect_batch, detect_scan
from detector.core import beam_trig
from detector.synthetic import corridor_scan


def _angle_err(a: float, b: float) -> float:
    d = (a - b) % math.pi
    return min(d, math.pi - d)


def test_recovers_a_known_corridor() -> None:
    rng = np.random.default_rng(0)
    r, a = corridor_scan(2.0, 3.0, 0.1, sigma=0.012, rng=rng)
    res = detect(r, a, rng=1)
    assert res.left is not None and res.right is not None
    assert res.left.distance == pytest.approx(2.0, abs=0.01)
    assert res.right.distance == pytest.approx(3.0, abs=0.01)
    assert _angle_err(res.left.angle, -0.1) < math.radians(0.3)
    assert _angle_err(res.right.angle, -0.1) < math.radians(0.3)
    assert res.width == pytest.approx(5.0, abs=0.02)
    assert res.centre_offset == pytest.approx(-0.5, abs=0.01)
    assert res.centre_heading == pytest.approx(-0.1, abs=0.005)
    # range noise acts along the beam, so the perpendicular residual is smaller than sigma
    assert 0.5 * 0.012 < res.left.rms < 0.012
    sd_d, sd_a = np.sqrt(np.diag(res.left.covariance))
    assert 0 < sd_d < 0.01 and 0 < sd_a < math.radians(0.2)


@given(
    width=st.floats(4.0, 7.0),
    share=st.floats(0.3, 0.7),
    yaw=st.floats(-0.25, 0.25),
    sigma=st.floats(0.0, 0.03),
    seed=st.integers(0, 1000),
)
@settings(max_examples=60, deadline=None)
def test_random_corridors_recovered_within_tolerance(width, share, yaw, sigma, seed) -> None:
    left, right = width * share, width * (1 - share)
    rng = np.random.default_rng(seed)
    r, a = corridor_scan(left, right, yaw, sigma=sigma, rng=rng)
    res = detect(r, a, rng=seed)
    assert res.left is not None and res.right is not None
    assert res.left.distance == pytest.approx(left, abs=0.03 + sigma)
    assert res.right.distance == pytest.approx(right, abs=0.03 + sigma)
    assert _angle_err(res.left.angle, -yaw) < math.radians(1.0)
    assert _angle_err(res.right.angle, -yaw) < math.radians(1.0)
    m = res.metrics
    assert 0.9 < m.reliability <= 1.0 and not m.one_sided


def test_walls_along_the_sensor_y_axis() -> None:
    # heading pi/2 in the sensor frame: the roadway runs along the sensor's y axis
    r, a = corridor_scan(2.5, 2.5, -math.pi / 2, fov_deg=360 - 0.5)
    res = detect(r, a, heading=math.pi / 2, rng=0)
    assert res.left is not None and res.right is not None
    assert abs(res.left.angle) == pytest.approx(math.pi / 2, abs=1e-3)
    assert res.left.distance == pytest.approx(2.5, abs=1e-3)
    assert res.metrics.heading_fit == pytest.approx(1.0, abs=1e-3)
    assert res.left.angle <= math.pi / 2 and res.left.angle > -math.pi / 2


def test_dense_quarter_degree_scans() -> None:
    rng = np.random.default_rng(2)
    r, a = corridor_scan(2.2, 2.8, 0.05, step_deg=0.25, range_max=30.0, sigma=0.03, rng=rng)
    assert r.shape == (1081,)
    res = detect(r, a, config={"range_max": 30.0}, rng=3)
    assert res.left.distance == pytest.approx(2.2, abs=0.02)
    assert res.right.distance == pytest.approx(2.8, abs=0.02)


def test_design_width_rejects_a_too_narrow_pair() -> None:
    r, a = corridor_scan(1.5, 1.5, 0.0)  # 3 m apart: below 4 m * (1 - 0.15)
    res = detect(r, a)
    assert (res.left is None) != (res.right is None)
    wide = detect(r, a, config={"design_width_min": 2.5})
    assert wide.left is not None and wide.right is not None


def test_one_wall_only_and_no_walls() -> None:
    r, a = corridor_scan(2.5, 100.0, 0.0)
    res = detect(r, a)
    assert res.left is not None and res.right is None
    m = res.metrics
    assert m.one_sided and all(math.isfinite(x) for x in (m.parallelism, m.heading_fit, m.inlier_share, m.reliability))
    assert math.isnan(res.width) and res.features()[3] == 0.0 and res.features()[6] == 0.0
    empty = detect(np.full(541, 20.0), a)
    assert empty.left is None and empty.right is None and empty.metrics.no_edges
    assert empty.metrics.reliability == 0.0
    assert np.all(empty.features() == 0.0)


@pytest.mark.parametrize("n", [0, 1, 3, 7])
def test_tiny_and_invalid_scans_never_raise(n: int) -> None:
    a = np.linspace(-1, 1, n)
    for r in (np.full(n, np.nan), np.full(n, np.inf), np.zeros(n), np.full(n, 3.0)):
        res = detect(r, a)
        assert res.left is None and res.right is None and res.n_valid <= n


@given(
    ranges=arrays(np.float64, st.integers(0, 600), elements=st.floats(allow_nan=True, allow_infinity=True, width=64)),
    heading=st.floats(-4, 4),
    seed=st.integers(0, 2**32),
)
@settings(max_examples=150, deadline=None)
def test_arbitrary_scans_never_raise_and_give_finite_output(ranges, heading, seed) -> None:
    a = np.linspace(-2.3, 2.3, ranges.shape[0])
    res = detect(ranges, a, heading=heading, rng=seed)
    m = res.metrics
    assert all(
        math.isfinite(x) and 0.0 <= x <= 1.0 for x in (m.parallelism, m.heading_fit, m.inlier_share, m.reliability)
    )
    f = res.features()
    assert f.shape == (11,) and np.isfinite(f).all() and (np.abs(f) <= 1.0).all()
    for line in (res.left, res.right):
        if line is not None:
            assert line.distance >= 0 and -math.pi / 2 < line.angle <= math.pi / 2
            assert np.isfinite(line.covariance).all()


def test_bad_input_raises_clear_errors() -> None:
    a = np.linspace(-1, 1, 10)
    with pytest.raises(ValueError, match="same length"):
        detect(np.ones(9), a)
    with pytest.raises(ValueError, match="1-D"):
        detect(np.ones((2, 10)), a)
    with pytest.raises(ValueError, match="heading must be finite"):
        detect(np.ones(10), a, heading=math.nan)
    with pytest.raises(ValueError, match="unknown option"):
        detect(np.ones(10), a, config={"threshold": 1})
    with pytest.raises(ValueError, match="inlier_threshold"):
        DetectorConfig(inlier_threshold=-1)
    with pytest.raises(ValueError, match="max_trials"):
        DetectorConfig(max_trials=0)
    with pytest.raises(TypeError, match="rng"):
        detect(np.ones(10), a, rng="seed")


def test_same_seed_same_output_and_batch_matches_single_detection() -> None:
    rng = np.random.default_rng(5)
    # range noise as wide as the inlier band: RANSAC's draws matter, so the batch must use the
    # very seeds that a single call with ``rng=int(seeds[i])`` uses
    scans = np.stack([corridor_scan(2.0 + 0.1 * i, 2.5, 0.02 * i, sigma=0.08, rng=rng)[0] for i in range(6)])
    a = corridor_scan(2, 2, 0)[1]
    x, y = detect(scans[0], a, rng=42), detect(scans[0], a, rng=42)
    np.testing.assert_array_equal(x.lines, y.lines)
    batch = detect_batch(scans, a, rng=7)
    assert len(np.unique(batch.seeds)) == 6
    for i in range(6):
        single = detect(scans[i], a, rng=int(batch.seeds[i]))
        np.testing.assert_array_equal(batch[i].lines, single.lines)
        np.testing.assert_array_equal(batch[i].labels, single.labels)
        np.testing.assert_allclose(single.left.distance, 2.0 + 0.1 * i, atol=0.05)
    others = [detect(scans[i], a, rng=int(batch.seeds[i]) + 1).lines for i in range(6)]
    assert any(not np.array_equal(o, batch[i].lines) for i, o in enumerate(others)), "the seeds matter here"
    np.testing.assert_array_equal(batch.features(), np.stack([batch[i].features() for i in range(6)]))


def test_edge_detector_matches_function_and_ros_style() -> None:
    r, a = corridor_scan(2.0, 3.0, 0.0)
    ed = EdgeDetector(a)
    np.testing.assert_array_equal(ed.detect(r, rng=3).lines, detect(r, a, rng=3).lines)
    np.testing.assert_allclose(ed.features(r, rng=3), detect(r, a, rng=3).features(), atol=1e-7)
    ros = detect_scan(r, a[0], a[1] - a[0], range_max=20.0, rng=3)
    np.testing.assert_allclose(ros.lines, detect(r, a, rng=3).lines, atol=1e-9)


def test_metrics_definition_reproduces_paper_rows() -> None:
    """Recomputed on the six simulated scenes: reliability is the mean of the three metrics (the
    paper's definition, which its Table 1 rows obey), and every scene clears the paper's 96 %."""
    import json

    from mine_nav_tools.reproduce import SCENE_SEED, SCENES, TABLES, SceneScanner, evaluate_scene

    paper = json.loads(TABLES.read_text())["table1_reliability_percent"]
    for key, family in SCENES.items():
        p, h, s, rel = paper[key]
        assert (p + h + s) / 3 == pytest.approx(rel, abs=0.01), f"the paper's row ({key})"
        ours = evaluate_scene(SceneScanner(family, SCENE_SEED), frames=3, seed=0)
        parts = ours["parallelism"], ours["heading_fit"], ours["inlier_share"]
        assert ours["reliability"] == pytest.approx(np.mean(parts), abs=1e-9)
        assert ours["reliability"] > 0.96, family


def test_heading_filter_rejects_cross_walls() -> None:
    # a wall across the heading 6 m ahead, plus the corridor: the cross wall must not be an edge
    r, a = corridor_scan(2.5, 2.5, 0.0)
    ahead = np.where(np.abs(a) < math.atan2(2.5, 6.0), 6.0 / np.cos(a), r)
    res = detect(np.minimum(r, ahead), a, rng=0)
    statuses = {g.status for g in res.regions}
    assert "bad_heading" in statuses
    assert abs(res.left.angle) < 0.02 and abs(res.right.angle) < 0.02


def test_dust_outliers_do_not_move_the_edges() -> None:
    rng = np.random.default_rng(9)
    r, a = corridor_scan(2.0, 3.0, 0.0, sigma=0.01, rng=rng)
    dust = rng.random(r.shape) < 0.1
    r = np.where(dust, rng.uniform(0.2, 1.0, r.shape) * r, r)
    res = detect(r, a, rng=1)
    assert res.left.distance == pytest.approx(2.0, abs=0.03)
    assert res.right.distance == pytest.approx(3.0, abs=0.03)


# --------------------------------------------------------------------------- EdgeTracker


def _yawed(yaw: float) -> tuple[np.ndarray, np.ndarray]:
    """A 2 m / 3 m corridor seen by a sensor yawed by ``yaw``: the walls run at -yaw in its frame."""
    return corridor_scan(2.0, 3.0, yaw, sigma=0.01, rng=np.random.default_rng(round(1000 * yaw) + 5000))


def test_tracker_follows_a_roadway_turning_past_the_heading_tolerance() -> None:
    r, a = _yawed(math.radians(30.0))
    assert detect(r, a, rng=0).left is None  # 30 deg is past the sensor-fixed gate's 20 deg
    tracker = EdgeTracker(a)
    for deg in range(0, 31, 3):  # the roadway turns away from the sensor 3 deg per scan
        r, _ = _yawed(math.radians(deg))
        f = tracker.features(r, rng=deg)
    assert f[0] == 1.0 and f[3] == 1.0
    assert f[1] * 20.0 == pytest.approx(2.0, abs=0.03) and f[4] * 20.0 == pytest.approx(3.0, abs=0.03)
    # angles stay relative to the sensor's heading, not to the gate
    assert f[2] * math.pi / 2 == pytest.approx(-math.radians(30.0), abs=math.radians(1.0))
    assert tracker.gate == pytest.approx(-math.radians(30.0), abs=math.radians(1.0))
    tracker.reset()
    assert tracker.gate == 0.0


def test_tracker_gate_is_bounded_and_returns_to_the_heading_when_edges_vanish() -> None:
    tracker = EdgeTracker(_yawed(0.0)[1], tracking={"max_offset_deg": 35.0}, heading=0.1)
    seen = []
    for deg in range(0, 70, 3):
        f = tracker.features(_yawed(math.radians(deg))[0], rng=deg)
        seen.append(f[0] > 0)
        assert abs(tracker.gate - 0.1) <= math.radians(35.0) + 1e-12
    # the walls lie at -deg, 0.1 rad off the heading: followed while within 35 + 20 deg of it (to 49 deg)
    assert all(seen[: 52 // 3]) and not any(seen[63 // 3 :])
    tracker.features(np.full(541, 20.0))  # no returns: nothing to follow
    assert tracker.gate == 0.1


def test_sensor_gate_is_the_plain_detector() -> None:
    tracker = EdgeTracker(_yawed(0.0)[1], tracking={"gate": "sensor"}, heading=0.05)
    det = EdgeDetector(_yawed(0.0)[1])
    for deg in (0, 10, 25, 5):
        r, _ = _yawed(math.radians(deg))
        np.testing.assert_array_equal(tracker.features(r, rng=deg), det.features(r, heading=0.05, rng=deg))
        assert tracker.gate == 0.05


def test_tracking_config_rejects_bad_values_with_the_valid_ones() -> None:
    with pytest.raises(ValueError, match=r"\['sensor', 'tracked'\]"):
        TrackingConfig(gate="vehicle")
    with pytest.raises(ValueError, match="max_offset_deg"):
        TrackingConfig(max_offset_deg=90.0)
    with pytest.raises(ValueError, match="valid options"):
        EdgeTracker(np.linspace(-2.0, 2.0, 100), tracking={"offset": 10.0})
    with pytest.raises(ValueError, match="heading"):
        EdgeTracker(np.linspace(-2.0, 2.0, 100), heading=math.nan)


@given(
    scans=st.lists(
        arrays(np.float64, 181, elements=st.one_of(st.floats(0.0, 30.0), st.just(math.inf), st.just(math.nan))),
        min_size=1,
        max_size=4,
    ),
    heading=st.floats(-1.0, 1.0),
)
@settings(max_examples=40, deadline=None)
def test_tracker_on_arbitrary_scans_keeps_features_and_gate_in_bounds(scans, heading) -> None:
    tracker = EdgeTracker(np.deg2rad(np.arange(-90.0, 91.0)), heading=heading)
    for k, r in enumerate(scans):
        f = tracker.features(r, rng=k)
        assert np.all(np.abs(f) <= 1.0)
        assert abs(tracker.gate - heading) <= math.radians(35.0) + 1e-12


def test_tracker_detect_is_features_with_the_full_result() -> None:
    a = _yawed(0.0)[1]
    by_features, by_detect = EdgeTracker(a), EdgeTracker(a)
    for deg in range(0, 31, 5):
        r, _ = _yawed(math.radians(deg))
        gate = by_detect.gate
        res = by_detect.detect(r, rng=deg)
        by_features.features(r, rng=deg)
        assert res.heading == gate  # judged by the gate it met
        np.testing.assert_array_equal(res.lines, by_features.last_lines)
        assert by_detect.gate == by_features.gate
    assert res.left is not None and res.left.angle == pytest.approx(-math.radians(30.0), abs=math.radians(1.0))


def test_beam_trig_follows_an_angle_array_changed_in_place() -> None:
    angles = np.linspace(-1.0, 1.0, 9)
    cos_a, _ = beam_trig(angles)
    assert np.array_equal(cos_a, np.cos(angles)) and beam_trig(angles.copy())[0] is cos_a
    angles[3] += 0.5
    cos_b, sin_b = beam_trig(angles)
    assert np.array_equal(cos_b, np.cos(angles)) and np.array_equal(sin_b, np.sin(angles))
    assert np.array_equal(beam_trig(angles[:5])[0], np.cos(angles[:5]))
