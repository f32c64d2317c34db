"""Lidar speed: one 541-beam scan in a roadway of 400 wall segments.

Reference measured in the same run: a per-ray pymunk ``segment_query_first`` loop on the same map.
Targets (issue 2): median <= 30 us, and >= 90x faster than the pymunk loop.

    python benchmarks/bench_lidar.py
"""

from __future__ import annotations

import math

import numpy as np
import pymunk
from _timing import pin_one_core, sample, summary

from mine_nav_env.sim.geometry import polylines_to_segments
from mine_nav_env.sim.lidar import LidarConfig, raycast, scan
from mine_nav_env.sim.scenario import Roughness, roughen


def roadway_400() -> np.ndarray:
    """A 100 m drift, 5 m wide, walls rough at 0.5 m spacing: 2 x 200 = 400 segments."""
    xs = np.linspace(0.0, 100.0, 201)
    walls = (np.column_stack([xs, np.full_like(xs, 2.5)]), np.column_stack([xs, np.full_like(xs, -2.5)]))
    segs = polylines_to_segments(list(roughen(walls, Roughness(0.05, 1.0, 0))))
    return segs[:400]


def main() -> None:
    pin_one_core()
    segs = roadway_400()
    cfg = LidarConfig()
    pose = (50.0, 0.4, 0.1)
    space = pymunk.Space()
    for x1, y1, x2, y2 in segs:
        space.add(pymunk.Segment(space.static_body, (x1, y1), (x2, y2), 0.0))
    ends = [
        (pose[0] + cfg.range_max * math.cos(pose[2] + a), pose[1] + cfg.range_max * math.sin(pose[2] + a))
        for a in cfg.angles
    ]
    everything = pymunk.ShapeFilter()

    def pymunk_scan() -> list:
        return [space.segment_query_first(pose[:2], e, 0.0, everything) for e in ends]

    # both give the same ranges
    ours, _ = raycast(segs, *pose, cfg)
    theirs = np.array([cfg.range_max if q is None else q.alpha * cfg.range_max for q in pymunk_scan()])
    assert np.max(np.abs(ours - theirs)) < 1e-6, "pymunk and the raycaster disagree"

    rng = np.random.default_rng(0)
    t_ours = sample(lambda: raycast(segs, *pose, cfg), 5000)
    t_noise = sample(lambda: scan(segs, pose, cfg, rng), 5000)
    t_pymunk = sample(pymunk_scan, 200)
    print(f"segments: {len(segs)}, beams: {cfg.n_beams}")
    print(summary("mine_nav_env lidar (exact, noise-free)", t_ours))
    print(summary("mine_nav_env lidar (with noise)", t_noise))
    print(summary("pymunk segment_query_first per ray", t_pymunk))
    ratio = np.median(t_pymunk) / np.median(t_ours)
    print(f"speed-up over the pymunk loop: {ratio:.0f}x  (target >= 90x; median target <= 30 us)")


if __name__ == "__main__":
    main()
