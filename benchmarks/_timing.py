"""Small timing helpers shared by the benchmark scripts."""

from __future__ import annotations

import os
import time
from collections.abc import Callable

import numpy as np


def pin_one_core() -> None:
    """Run on one core, as the targets are stated."""
    if hasattr(os, "sched_setaffinity"):
        os.sched_setaffinity(0, {sorted(os.sched_getaffinity(0))[0]})


def sample(fn: Callable[[], object], repeats: int, warmup: int = 20) -> np.ndarray:
    """Per-call wall times in microseconds."""
    for _ in range(warmup):
        fn()
    out = np.empty(repeats)
    for i in range(repeats):
        t = time.perf_counter_ns()
        fn()
        out[i] = (time.perf_counter_ns() - t) / 1e3
    return out


def summary(name: str, us: np.ndarray) -> str:
    return f"{name:44s} median {np.median(us):9.1f} us   p99 {np.percentile(us, 99):9.1f} us"
