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


def sample_interleaved(
    fns: dict[str, tuple[Callable[[], object], int]], rounds: int, warmup: int = 20
) -> dict[str, np.ndarray]:
    """Per-call wall times in microseconds of several functions, ``fns[name] = (fn, calls per
    round)``, taken in turns round after round: a machine whose speed drifts over seconds then
    slows every function alike, and their ratios hold."""
    for fn, _ in fns.values():
        for _ in range(warmup):
            fn()
    out = {name: np.empty(rounds * calls) for name, (_, calls) in fns.items()}
    for r in range(rounds):
        for name, (fn, calls) in fns.items():
            times = out[name]
            for i in range(r * calls, (r + 1) * calls):
                t = time.perf_counter_ns()
                fn()
                times[i] = (time.perf_counter_ns() - t) / 1e3
    return out


def summary(name: str, us: np.ndarray) -> str:
    return f"{name:44s} median {np.median(us):9.1f} us   p99 {np.percentile(us, 99):9.1f} us"
