"""Openings tracked across scans: a branch seen once stays known while the sensor moves on.

From inside a junction, or with its mouth at a grazing angle, one scan often shows no gap in the
drift's wall line where the previous scans did (``find_openings`` works on one scan). An
``OpeningTracker`` keeps each opening it has seen, carried into every new sensor frame by the
odometry the caller passes (the detector knows nothing of how the sensor moves). A sighting
continues the track whose mouth it matches; an opening seen at least ``confirm`` times is
remembered, moved by the odometry, until the sensor has travelled ``memory`` m without seeing it
again (``unbounded_memory`` for a mouth whose far end was out of view) or it lies beyond
``max_range``::

    from detector import OpeningTracker, detect, find_openings
    tracker = OpeningTracker()
    for ranges, motion in scans:  # motion: this scan's sensor pose in the previous scan's frame
        openings = tracker.update(find_openings(detect(ranges, angles)), motion)

The result is every opening of the new scan, as given, and the remembered ones it did not show,
nearest first: ``Opening`` records, so code that reads ``find_openings`` reads them too.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import NamedTuple

from mine_nav_common.angles import wrap_angle
from mine_nav_common.options import build, in_range, integer, positive

from .openings import Opening


@dataclass(frozen=True)
class OpeningTrackingConfig:
    """How openings are matched and remembered from scan to scan (lengths in m, angles in deg)."""

    match_distance: float = 1.5
    """A sighting continues the track whose mouth centre, carried into the new scan's frame, lies
    this close to its own (the nearest pairs first), m."""
    match_angle_deg: float = 30.0
    """... with their mouth lines within this angle, deg (0-90)."""
    confirm: int = 5
    """Sightings a track needs before it is remembered through scans that do not show it (a
    single sighting is forgotten at once: one scan's stray gap is not carried on)."""
    memory: float = 10.0
    """A remembered track is dropped once the sensor has travelled this far since its last sighting, m."""
    max_range: float = 15.0
    """... or once its mouth centre lies farther than this from the sensor, m."""
    unbounded_memory: float = 2.5
    """A track whose mouth's far end was not seen (``Opening.bounded`` False: its extent is only
    what was in view) is dropped after this many metres without a sighting instead, m."""

    def __post_init__(self) -> None:
        positive(self, "match_distance", "max_range")
        positive(self, "memory", "unbounded_memory", allow_zero=True)
        in_range(self, "match_angle_deg", 0.0, 90.0)
        integer(self, "confirm", 1)


class Track(NamedTuple):
    """One opening as the tracker knows it, in the last scan's sensor frame."""

    opening: Opening
    """The last sighting, carried into the last scan's frame by the odometry since."""
    sightings: int
    """How many scans have shown it."""
    travelled: float
    """How far the sensor has moved since the last of them, m (0: the last scan showed it)."""


def moved(opening: Opening, dx: float, dy: float, dtheta: float) -> Opening:
    """``opening`` in the frame of a sensor that moved by (dx, dy) m and turned by ``dtheta`` rad,
    both in the opening's own frame."""
    c, s = math.cos(dtheta), math.sin(dtheta)
    (ax, ay), (bx, by), (px, py) = opening.start, opening.end, opening.axis_crossing
    ax, ay, bx, by, px, py = ax - dx, ay - dy, bx - dx, by - dy, px - dx, py - dy
    start, end = (c * ax + s * ay, c * ay - s * ax), (c * bx + s * by, c * by - s * bx)
    cx, cy = 0.5 * (start[0] + end[0]), 0.5 * (start[1] + end[1])
    o = opening
    return Opening(
        math.atan2(cy, cx), math.hypot(cx, cy), o.width, o.side, wrap_angle(o.axis - dtheta), o.axis_sigma,
        o.axis_from_walls, start, end, o.bounded, o.support, (c * px + s * py, c * py - s * px), o.depth,
    )  # fmt: skip


class OpeningTracker:
    """Openings of a sequence of scans from one sensor. Call :meth:`reset` between sequences."""

    def __init__(self, config: OpeningTrackingConfig | dict | None = None) -> None:
        self.config = build(OpeningTrackingConfig, config, "OpeningTrackingConfig")
        self._cos_match = math.cos(math.radians(self.config.match_angle_deg))
        self.reset()

    def reset(self) -> None:
        """Forget every opening."""
        self._tracks: list[Track] = []

    @property
    def tracks(self) -> tuple[Track, ...]:
        """What the tracker knows after the last update, nearest first (unconfirmed single sightings too)."""
        return tuple(self._tracks)

    def update(
        self, openings: Sequence[Opening], motion: tuple[float, float, float] = (0.0, 0.0, 0.0)
    ) -> tuple[Opening, ...]:
        """Fold in one scan's openings; ``motion``: (dx, dy, dtheta), the new scan's sensor pose in
        the previous scan's sensor frame (m, m, rad). Returns the new scan's openings and the
        remembered ones it did not show, nearest first."""
        dx, dy, dth = map(float, motion)
        if not math.isfinite(dx + dy + dth):  # NaN and inf alike
            raise ValueError(f"OpeningTracker.update: motion must be finite (dx, dy, dtheta), got {motion!r}")
        cfg = self.config
        step = math.hypot(dx, dy)
        carried = [Track(moved(t.opening, dx, dy, dth), t.sightings, t.travelled + step) for t in self._tracks]
        taken: dict[int, int] = {}  # track -> the opening that continues it
        if openings and carried:
            new_lines = [o.direction for o in openings]
            lines = [t.opening.direction for t in carried]
            pairs = sorted(
                (d, i, j)
                for i, o in enumerate(openings)
                for j, t in enumerate(carried)
                if (d := math.dist(o.centre, t.opening.centre)) <= cfg.match_distance
                and abs(math.cos(new_lines[i] - lines[j])) >= self._cos_match
            )
            used: set[int] = set()
            for _, i, j in pairs:
                if i not in used and j not in taken:
                    used.add(i)
                    taken[j] = i
        sightings = {i: carried[j].sightings for j, i in taken.items()}
        tracks = [Track(o, sightings.get(i, 0) + 1, 0.0) for i, o in enumerate(openings)]
        tracks += [
            t
            for j, t in enumerate(carried)
            if j not in taken
            and t.sightings >= cfg.confirm
            and t.travelled <= (cfg.memory if t.opening.bounded else cfg.unbounded_memory)
            and t.opening.range <= cfg.max_range
        ]
        tracks.sort(key=lambda t: t.opening.range)
        self._tracks = tracks
        return tuple(t.opening for t in tracks)


__all__ = ["OpeningTracker", "OpeningTrackingConfig", "Track", "moved"]
