"""Detector speed: the whole pipeline on one 541-beam LMS111-like scan of a 5 m drift.

Reference measured in the same run: ``skimage.measure.ransac`` with ``LineModelND`` fitting
one wall (the left wall's points of the same scan). Targets (issue 3): median <= 100 us, and
the whole detector <= 0.3x that single fit.

    python benchmarks/bench_detector.py
"""

from __future__ import annotations

import numpy as np
from _timing import pin_one_core, sample, summary

from detector import EdgeDetector, detect
from detector.synthetic import corridor_scan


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
    t_detect = sample(lambda: detect(ranges, angles, rng=1), 3000)
    t_obj = sample(lambda: ed.detect(ranges, rng=1), 3000)
    t_feat = sample(lambda: ed.features(ranges, rng=1), 3000)
    t_sk = sample(sk, 100, warmup=5)
    print(f"scan: {len(ranges)} beams, {len(left)} left-wall points for the skimage fit")
    print(summary("detector.detect (whole pipeline)", t_detect))
    print(summary("EdgeDetector.detect", t_obj))
    print(summary("EdgeDetector.features (env path)", t_feat))
    print(summary("skimage ransac LineModelND, one wall", t_sk))
    print(f"whole detector / one skimage wall fit: {np.median(t_detect) / np.median(t_sk):.3f}x  (target <= 0.3x)")


if __name__ == "__main__":
    main()
