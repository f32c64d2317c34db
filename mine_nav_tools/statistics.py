"""Statistics over seeds for learning curves: the interquartile mean (IQM) and 95 % bootstrap
confidence intervals, as rliable (Agarwal et al. 2021) reports them.

Computed with scipy rather than rliable: rliable 1.2 pins ``arch<8``, and arch 7 fails to import
beside pandas 3, which the rest of the stack installs.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from scipy import stats

CONFIDENCE = 0.95
RESAMPLES = 2_000


class Estimate(NamedTuple):
    """A point estimate and its confidence interval (NaN where there are fewer than two seeds)."""

    value: float
    low: float
    high: float

    @property
    def significant(self) -> bool:
        """The interval excludes zero (for a difference)."""
        return bool(self.low > 0.0 or self.high < 0.0)


def iqm(values: np.ndarray, axis: int = -1) -> np.ndarray:
    """The interquartile mean: the mean of the middle half (25 % trimmed from each end)."""
    return stats.trim_mean(values, 0.25, axis=axis)


def _interval(samples: tuple[np.ndarray, ...], statistic, seed: int) -> tuple[float, float]:
    if min(len(s) for s in samples) < 2:
        return float("nan"), float("nan")
    if all(np.ptp(s) == 0.0 for s in samples):  # no spread to resample (scipy would warn and give NaN)
        value = float(statistic(*samples, axis=-1))
        return value, value
    result = stats.bootstrap(
        samples, statistic, n_resamples=RESAMPLES, confidence_level=CONFIDENCE, method="percentile",
        paired=False, vectorized=True, random_state=np.random.default_rng(seed),
    )  # fmt: skip
    return float(result.confidence_interval.low), float(result.confidence_interval.high)


def iqm_estimate(values: np.ndarray, seed: int = 0) -> Estimate:
    """The IQM of one value per seed, with its 95 % percentile-bootstrap interval over seeds."""
    x = np.asarray(values, dtype=np.float64)
    return Estimate(float(iqm(x)), *_interval((x,), lambda a, axis: iqm(a, axis), seed))


def iqm_difference(a: np.ndarray, b: np.ndarray, seed: int = 0) -> Estimate:
    """IQM(a) - IQM(b) for independent seeds, with its 95 % bootstrap interval (each group
    resampled on its own): significant at the 5 % level where the interval excludes zero."""
    x, y = np.asarray(a, dtype=np.float64), np.asarray(b, dtype=np.float64)
    diff = lambda p, q, axis: iqm(p, axis) - iqm(q, axis)  # noqa: E731
    return Estimate(float(iqm(x) - iqm(y)), *_interval((x, y), diff, seed))
