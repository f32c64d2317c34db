"""The generator's roadways can be driven along the route it draws; so can the hand-made scenarios."""

from pathlib import Path

import gymnasium as gym
import pytest

import mine_nav_env  # noqa: F401
from agents.drivability import drive
from mine_nav_env import load_scenario

SCENARIOS = sorted((Path(__file__).parents[1] / "scenarios").glob("*.yaml"))


@pytest.mark.parametrize("seed", [7024, 7049])
def test_a_turn_into_a_narrow_branch_needs_the_widening_to_go_on(seed: int) -> None:
    """Seeds where the oracle, holding the route, touched a 4 m branch's wall with the front body
    just past the turn: with the widening continued 6 m into the branch it finishes."""
    as_v0 = drive("irregular_intersection", 1, seed, {})
    assert as_v0["failures"]["collision"] == [seed]
    assert drive("irregular_intersection", 1, seed, {"exit_widening": 6.0})["finished"] == 1.0


def test_exit_widening_validates() -> None:
    with pytest.raises(ValueError, match="exit_widening must be a finite number >= 0"):
        gym.make("MineNav-v0", roadway={"exit_widening": -1.0})


def test_there_are_eight_or_more_hand_made_scenarios() -> None:
    assert len(SCENARIOS) >= 8
    names = {load_scenario(p).name for p in SCENARIOS}
    assert {"y_left_40", "y_right_50", "crosscut_slashed_right", "narrow_rough", "s_bend", "wide_turn"} <= names


@pytest.mark.slow
@pytest.mark.parametrize("path", SCENARIOS, ids=[p.stem for p in SCENARIOS])
def test_the_oracle_drives_each_hand_made_scenario_to_its_goal(path: Path) -> None:
    """Every episode that starts clear of the walls ends at the goal. A start in contact (the
    start noise in a narrow drift) ends at the first step; those are counted apart, not passed."""
    result = drive(str(path), 4, 0, {})
    failures = result["failures"]
    later = {kind: seeds for kind, seeds in failures.items() if kind != "collision_at_start"}
    assert all(seeds == [] for seeds in later.values()), f"{path.name}: {later}"
    assert len(failures["collision_at_start"]) <= 2
