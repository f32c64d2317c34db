"""``mine_nav_common.parallel.run_tasks``: results in order, errors named, workers that always end."""

import subprocess
import sys
from pathlib import Path

import pytest

from mine_nav_common.parallel import TaskError, run_tasks


def run_python(code: str, timeout: float) -> list[str]:
    """The words ``code`` prints, run by a fresh interpreter in the project's folder; its stderr on failure."""
    out = subprocess.run(
        [sys.executable, "-c", code], cwd=Path(__file__).parents[1], capture_output=True, text=True, timeout=timeout
    )
    assert out.returncode == 0, out.stderr
    return out.stdout.split()


def _square_or_fail(x: int) -> int:
    if x == 3:
        raise ValueError("three")
    return x * x


@pytest.mark.parametrize("workers", [1, 2])
def test_results_come_in_the_items_order_and_a_failure_names_its_item(workers: int) -> None:
    seen: list[int] = []
    assert run_tasks(_square_or_fail, [5, 1, 4], workers, on_result=lambda item, _: seen.append(item)) == [25, 1, 16]
    assert sorted(seen) == [1, 4, 5]
    with pytest.raises(TaskError, match=r"item 3 failed: ValueError: three"):
        run_tasks(_square_or_fail, [1, 3, 2], workers, describe=lambda x: f"item {x}")
    with pytest.raises(ValueError, match="workers must be an integer >= 1"):
        run_tasks(_square_or_fail, [1], 0)


def test_workers_end_even_when_the_parent_catches_sigterm() -> None:
    """SDL (pygame) catches SIGTERM in the process that initialises it; forked workers inherit the
    handler, and a pool that stopped them by SIGTERM waited for them forever."""
    code = (
        "import signal\n"
        "from mine_nav_common.parallel import run_tasks\n"
        "signal.signal(signal.SIGTERM, lambda *_: None)\n"
        "print(run_tasks(abs, [-1, -2, -3, -4], 2))\n"
        "try:\n"
        "    run_tasks(lambda x: 1 // x, [1, 0, 2, 3], 2)\n"
        "except Exception as exc:\n"
        "    print(type(exc).__name__)\n"
    )
    assert run_python(code, timeout=60) == ["[1,", "2,", "3,", "4]", "TaskError"]


def test_a_worker_stopped_before_it_has_started_still_ends() -> None:
    """``terminate`` can reach a worker between its fork and its start-up, while it still has the
    parent's SIGTERM handler: here the second worker is held there while the first one fails."""
    code = (
        "import os, signal, time\n"
        "from mine_nav_common.parallel import run_tasks\n"
        "signal.signal(signal.SIGTERM, lambda *_: None)\n"
        "forks = [0]\n"
        "os.register_at_fork(after_in_parent=lambda: forks.__setitem__(0, forks[0] + 1),\n"
        "                    after_in_child=lambda: time.sleep(2.0 if forks[0] else 0.0))\n"
        "try:\n"
        "    run_tasks(lambda x: 1 // x, [0, 1, 2, 3], 2)\n"
        "except Exception as exc:\n"
        "    print(type(exc).__name__)\n"
    )
    assert run_python(code, timeout=30) == ["TaskError"]
