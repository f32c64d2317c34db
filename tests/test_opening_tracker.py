"""Openings tracked across scans (detector.OpeningTracker): known answers on hand-made openings and
on a drive past a T junction, bad input, and arbitrary sequences."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from detector import Opening, OpeningTracker, OpeningTrackingConfig, Side, detect, find_openings
from detector.opening_tracker import moved
from detector.synthetic import segments_scan


def _opening(x0: float, x1: float, y: float = 2.5) -> Opening:
    """A mouth in the wall y = ``y`` (sensor frame) from x0 to x1, its branch square to it."""
    cx = 0.5 * (x0 + x1)
    return Opening(
        math.atan2(y, cx), math.hypot(cx, y), x1 - x0, Side.LEFT, math.pi / 2, 0.02, True,
        (x0, y), (x1, y), True, 10, (cx, y), 5.0,
    )  # fmt: skip


def _centres(openings) -> list[tuple[float, float]]:
    return [o.centre for o in openings]


def test_moving_an_opening_is_the_frame_change_of_its_points() -> None:
    o = moved(_opening(6.0, 10.0), 1.0, 0.5, 0.1)
    c, s = math.cos(0.1), math.sin(0.1)
    for (x, y), (mx, my) in (((6.0, 2.5), o.start), ((10.0, 2.5), o.end), ((8.0, 2.5), o.axis_crossing)):
        assert mx == pytest.approx(c * (x - 1.0) + s * (y - 0.5))
        assert my == pytest.approx(-s * (x - 1.0) + c * (y - 0.5))
    assert o.axis == pytest.approx(math.pi / 2 - 0.1)
    assert o.range == pytest.approx(math.hypot(*o.centre)) and o.bearing == pytest.approx(math.atan2(*o.centre[::-1]))
    assert o.width == 4.0 and o.side is Side.LEFT and o.axis_from_walls


def test_a_confirmed_opening_is_remembered_where_the_odometry_carries_it() -> None:
    tracker = OpeningTracker({"confirm": 3})
    step = (0.5, 0.0, 0.0)
    for k in range(3):  # the same mouth seen from 0, 0.5 and 1 m
        out = tracker.update([_opening(6.0 - 0.5 * k, 10.0 - 0.5 * k)], step if k else (0.0, 0.0, 0.0))
        assert len(out) == 1
    assert tracker.tracks[0].sightings == 3
    out = tracker.update([], (1.0, 0.0, 0.1))  # not in this scan: remembered, moved
    c, s = math.cos(0.1), math.sin(0.1)
    assert _centres(out) == [pytest.approx((c * 6.0 + s * 2.5, -s * 6.0 + c * 2.5))]
    assert tracker.tracks[0].travelled == pytest.approx(1.0)


def test_an_opening_seen_fewer_than_confirm_times_is_forgotten_at_once() -> None:
    tracker = OpeningTracker({"confirm": 3})
    tracker.update([_opening(6.0, 10.0)])
    tracker.update([_opening(5.8, 9.8)], (0.2, 0.0, 0.0))
    assert tracker.update([], (0.2, 0.0, 0.0)) == ()


def test_a_remembered_opening_is_dropped_after_memory_metres_or_beyond_max_range() -> None:
    tracker = OpeningTracker({"confirm": 1, "memory": 10.0, "max_range": 15.0})
    tracker.update([_opening(-2.0, 2.0)])
    assert len(tracker.update([], (4.0, 0.0, 0.0))) == 1
    assert len(tracker.update([], (4.0, 0.0, 0.0))) == 1  # 8 m travelled
    assert tracker.update([], (4.0, 0.0, 0.0)) == ()  # 12 m
    tracker.reset()
    tracker.update([_opening(10.0, 14.0)])
    assert tracker.update([], (-3.0, 0.0, 0.0)) == ()  # its centre 15.2 m away


def test_a_mouth_whose_far_end_was_not_seen_is_remembered_for_unbounded_memory_metres() -> None:
    tracker = OpeningTracker({"confirm": 1, "memory": 10.0, "unbounded_memory": 2.5})
    tracker.update([_opening(-2.0, 2.0), _opening(3.0, 9.0)._replace(bounded=False)])
    assert len(tracker.update([], (2.0, 0.0, 0.0))) == 2
    (left,) = tracker.update([], (1.0, 0.0, 0.0))  # 3 m travelled: the partly seen mouth is gone
    assert left.bounded and left.centre == pytest.approx((-3.0, 2.5))


def test_a_sighting_continues_only_a_track_close_enough_and_along_its_line() -> None:
    tracker = OpeningTracker({"confirm": 1, "match_distance": 1.5, "match_angle_deg": 30.0})
    tracker.update([_opening(6.0, 10.0)])
    far = tracker.update([_opening(9.0, 13.0)])  # 3 m on: another opening
    assert len(far) == 2 and sorted(t.sightings for t in tracker.tracks) == [1, 1]
    tracker.reset()
    tracker.update([_opening(6.0, 10.0)])
    across = _opening(6.0, 10.0)._replace(start=(8.0, 0.5), end=(8.0, 4.5))  # the same centre, square to it
    assert len(tracker.update([across])) == 2
    tracker.reset()
    tracker.update([_opening(6.0, 10.0)])
    tracker.update([_opening(6.5, 10.5)])
    assert [t.sightings for t in tracker.tracks] == [2]


def test_driving_past_a_t_the_tracker_keeps_the_mouth_the_scans_lose() -> None:
    """A 5 m drift with a 5 m branch to the left, its mouth from x = 6 to 11 m: the sensor drives
    from x = 0 in 0.25 m steps; from x = 3 m on, its scans are withheld (as from inside a bell)."""
    walls = np.array(
        [[-8, 2.5, 6, 2.5], [11, 2.5, 40, 2.5], [-8, -2.5, 40, -2.5], [6, 2.5, 6, 17.5], [11, 2.5, 11, 17.5]], float
    )
    tracker = OpeningTracker()
    rng = np.random.default_rng(0)
    seen = 0
    for k in range(25):
        x = 0.25 * k
        segs = walls - np.array([x, 0.0, x, 0.0])
        openings = find_openings(detect(*segments_scan(segs, sigma=0.01, rng=rng), rng=1)) if x < 3.0 else ()
        out = tracker.update(openings, (0.25, 0.0, 0.0) if k else (0.0, 0.0, 0.0))
        mouth = [o for o in out if o.side is Side.LEFT and math.dist(o.centre, (8.5 - x, 2.5)) < 1.0]
        seen += bool(openings)
        if x >= 3.0:
            assert len(mouth) == 1, f"lost at x = {x}"
            ends = sorted((mouth[0].start[0], mouth[0].end[0]))
            assert ends == [pytest.approx(6.0 - x, abs=0.8), pytest.approx(11.0 - x, abs=0.8)]
    assert seen >= 3


def test_the_tracker_validates_its_config_and_motion() -> None:
    bad_values = (
        {"match_distance": 0.0}, {"match_angle_deg": 95.0}, {"confirm": 0}, {"confirm": 2.5}, {"memory": -1},
        {"unbounded_memory": math.nan},
    )  # fmt: skip
    for bad in bad_values:
        with pytest.raises(ValueError, match="OpeningTrackingConfig"):
            OpeningTrackingConfig(**bad)
    with pytest.raises(ValueError, match="valid options"):
        OpeningTracker({"remember": 5})
    tracker = OpeningTracker()
    for motion in ((math.nan, 0.0, 0.0), (0.0, math.inf, 0.0), (0.0, 0.0, -math.inf)):
        with pytest.raises(ValueError, match="motion must be finite"):
            tracker.update([], motion)


_openings = st.lists(
    st.tuples(st.floats(-30, 30), st.floats(-30, 30), st.floats(0.5, 15), st.floats(-math.pi, math.pi)).map(
        lambda t: _opening(t[0], t[0] + t[2], t[1])._replace(axis=t[3])
    ),
    max_size=5,
)


@settings(max_examples=60, deadline=None)
@given(
    st.lists(
        st.tuples(_openings, st.tuples(st.floats(-3, 3), st.floats(-3, 3), st.floats(-math.pi, math.pi))),
        min_size=1,
        max_size=12,
    )
)
def test_arbitrary_sequences_give_finite_openings_that_include_each_scans_own(sequence) -> None:
    tracker = OpeningTracker({"confirm": 2})
    for openings, motion in sequence:
        out = tracker.update(openings, motion)
        assert all(o in out for o in openings)
        assert [o.range for o in out] == sorted(o.range for o in out)
        for o in out:
            assert all(math.isfinite(v) for v in (o.bearing, o.range, o.axis, *o.start, *o.end, *o.axis_crossing))
            assert o in openings or o.range <= tracker.config.max_range
