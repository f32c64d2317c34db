"""Independent tasks over the machine's cores, results in order: the same whatever the worker count.

``run_tasks(task, items, workers)`` calls ``task(item)`` for every item and returns the results in
the items' order. With ``workers`` > 1 the calls run in that many forked processes: each inherits
``task`` (a closure may hold unpicklable state, as an env or a loaded policy), and only the items
and results cross processes. A task that raises is raised again in the caller as a ``TaskError``
naming the item (``describe``), with the worker's traceback.

Forking needs a POSIX system; elsewhere ``run_tasks`` runs the tasks in this process.
"""

from __future__ import annotations

import multiprocessing
import os
import signal
import sys
import traceback
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from typing import Any, TypeVar

T = TypeVar("T")
R = TypeVar("R")

_TASK: Callable[[Any], Any] | None = None  # what forked workers run: set before the pool forks


class TaskError(RuntimeError):
    """A task failed; the message names its item and carries the worker's traceback."""


def default_workers() -> int:
    """The cores this process may use."""
    return len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count() or 1


def _start_worker() -> None:
    """In a forked worker: torch, if loaded, computes on this thread alone. A torch that ran a
    parallel region before the fork would otherwise wait forever on its thread pool, which the
    fork did not copy; and the workers already use every core. SIGTERM ends the worker: a
    handler inherited from the parent (SDL's, once pygame is initialised, only queues a quit
    event) would leave ``Pool.terminate`` waiting for it forever. The worker is forked with
    SIGTERM blocked (``_sigterm_blocked``) and unblocks it only once the default is back, so a
    ``terminate`` that comes before this line still ends it."""
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGTERM})
    torch = sys.modules.get("torch")
    if torch is not None:
        torch.set_num_threads(1)


@contextmanager
def _sigterm_blocked() -> Iterator[None]:
    """SIGTERM blocked in this thread (and so in the threads and processes it starts) meanwhile."""
    old = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGTERM})
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, old)


def _run(index_item: tuple[int, Any]) -> tuple[int, bool, Any]:
    index, item = index_item
    try:
        return index, True, _TASK(item)
    except Exception as exc:  # raised again in the parent, with the item named
        return index, False, f"{type(exc).__name__}: {exc}\n{traceback.format_exc()}"


def run_tasks(
    task: Callable[[T], R],
    items: Sequence[T],
    workers: int = 1,
    describe: Callable[[T], str] = repr,
    on_result: Callable[[T, R], None] | None = None,
) -> list[R]:
    """``[task(item) for item in items]``, over ``workers`` processes; ``on_result(item, result)``
    runs in this process as each result arrives (in completion order), e.g. to move a progress bar."""
    if not isinstance(workers, int) or isinstance(workers, bool) or workers < 1:
        raise ValueError(f"workers must be an integer >= 1, got {workers!r}")
    results: list[Any] = [None] * len(items)
    if workers == 1 or len(items) <= 1 or os.name != "posix":
        for index, item in enumerate(items):
            try:
                results[index] = task(item)
            except Exception as exc:
                raise TaskError(f"{describe(item)} failed: {type(exc).__name__}: {exc}") from exc
            if on_result is not None:
                on_result(item, results[index])
        return results
    global _TASK
    _TASK = task
    try:
        with _sigterm_blocked():  # the pool's threads too, which fork replacement workers
            pool = multiprocessing.get_context("fork").Pool(min(workers, len(items)), _start_worker)
        try:
            for index, ok, value in pool.imap_unordered(_run, enumerate(items)):
                if not ok:
                    raise TaskError(f"{describe(items[index])} failed: {value}")
                results[index] = value
                if on_result is not None:
                    on_result(items[index], value)
        except BaseException:
            pool.terminate()
            raise
        pool.close()  # every task is done: the workers leave on their own
        pool.join()
    finally:
        _TASK = None
    return results
