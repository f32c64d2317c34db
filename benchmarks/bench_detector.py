"""Detector speed: the whole pipeline on one 541-beam LMS111-like scan of a 5 m drift.

Reference measured in the same run, in turns with the rest (``sample_interleaved``):
``skimage.measure.ransac`` with ``LineModelND`` fitting one wall (the left wall's points of the
same scan). Targets (issue 3): median <= 100 us, and
the whole detector <= 0.3x that single fit. Edges plus openings (``find_openings``, issue 12),
in the drift and at a T junction: <= 80 us; what ``OpeningTracker.update`` adds at the T is
printed beside them.

    python benchmarks/bench_detector.py
"""

from __future__ import annotations

import numpy as np
from _timing import pin_one_core, sample_interleaved, summary

from detector import EdgeDetector, OpeningTracker, detect, find_openings
from detector.openings import opening_records
from detector.synthetic import corridor_scan, segments_scan

# a 5 m drift with a 5 m branch to the left whose mouth lies 6-11 m ahead of the sensor
T_JUNCTION = np.array(
    [[-8, 2.5, 6, 2.5], [11, 2.5, 40, 2.5], [-8, -2.5, 40, -2.5], [6, 2.5, 6, 17.5], [11, 2.5, 11, 17.5]], float
)


def main() -> None:
    pin_one_core()
    from skimage.measure import LineModelND, ransac

    rng = np.random.default_rng(0)
    ranges, angles = corridor_scan(2.2, 2.8, 0.08, sigma=0.012, rng=rng)
    res = detect(ranges, angles, rng=1)
    assert res.left is not None and res.right is not None
    pts = res.points[np.isfinite(res.points[:, 0])]
    left = pts[pts[:, 1] > 0]

    def sk() -> object:
        return ransac(left, LineModelND, min_samples=2, residual_threshold=0.08, max_trials=60, rng=1)

    ed = EdgeDetector(angles)
    tr, ta = segments_scan(T_JUNCTION, sigma=0.012, rng=rng)
    assert find_openings(detect(tr, ta, rng=1)), "the T's mouth is found"
    tracker = OpeningTracker()  # the same scan again and again: each update matches its track
    t = sample_interleaved(
        {
            "detect": (lambda: detect(ranges, angles, rng=1), 100),
            "object": (lambda: ed.detect(ranges, rng=1), 100),
            "features": (lambda: ed.features(ranges, rng=1), 100),
            "skimage": (sk, 10),
            "open": (lambda: find_openings(detect(ranges, angles, rng=1)), 100),
            "detect_t": (lambda: detect(tr, ta, rng=1), 100),
            "open_t": (lambda: find_openings(detect(tr, ta, rng=1)), 100),
            "records_t": (lambda: opening_records(detect(tr, ta, rng=1)), 100),
            "tracked_t": (lambda: tracker.update(find_openings(detect(tr, ta, rng=1))), 100),
        },
        rounds=30,
    )
    t_detect, t_obj, t_feat, t_sk, t_open, t_open_t = (
        t[k] for k in ("detect", "object", "features", "skimage", "open", "open_t")
    )
    print(f"scan: {len(ranges)} beams, {len(left)} left-wall points for the skimage fit")
    print(summary("detector.detect (whole pipeline)", t_detect))
    print(summary("EdgeDetector.detect", t_obj))
    print(summary("EdgeDetector.features (env path)", t_feat))
    print(summary("skimage ransac LineModelND, one wall", t_sk))
    print(summary("detect + find_openings, drift", t_open))
    print(summary("detector.detect, T junction", t["detect_t"]))
    print(summary("detect + find_openings, T junction", t_open_t))
    print(summary("detect + opening_records, T junction", t["records_t"]))
    print(summary("detect + find_openings + OpeningTracker.update, T junction", t["tracked_t"]))
    print(f"whole detector / one skimage wall fit: {np.median(t_detect) / np.median(t_sk):.3f}x  (target <= 0.3x)")
    rows = (
        ("drift", t_open),
        ("T junction", t_open_t),
        ("T junction, records", t["records_t"]),
        ("T junction, tracked", t["tracked_t"]),
    )
    for name, times in rows:
        print(f"edges + openings, {name} / one skimage wall fit: {np.median(times) / np.median(t_sk):.3f}x")


if __name__ == "__main__":
    main()
