"""The generator's roadways can be driven along the route it draws; so can the hand-made scenarios."""

from pathlib import Path

import gymnasium as gym
import pytest

import mine_nav_env
from agents.drivability import drive
from mine_nav_env import load_scenario

SCENARIOS = sorted((Path(__file__).parents[1] / "scenarios").glob("*.yaml"))
TEST_SET = sorted((Path(__file__).parents[1] / "scenarios" / "test").glob("*.yaml"))


@pytest.mark.parametrize("seed", [7024, 7049])
def test_a_turn_into_a_narrow_branch_needs_the_widening_to_go_on(seed: int) -> None:
    """Seeds where the oracle, holding the route, touched a 4 m branch's wall with the front body
    just past the turn (v0's roadways): with the widening continued 6 m into the branch (v1) it finishes."""
    as_v0 = drive("irregular_intersection", 1, seed, {"exit_widening": 0.0}, "MineNav-v3")
    assert as_v0["failures"]["collision"] == [seed]
    assert drive("irregular_intersection", 1, seed, {}, "MineNav-v3")["finished"] == 1.0


@pytest.mark.parametrize("seed", [7006, 7017])
def test_a_mixed_roadway_goes_back_to_its_design_width_after_a_narrow_branch(seed: int) -> None:
    """Seeds where the pieces after a 4.0-4.4 m branch kept its width and the oracle met a wall in
    their turns (v0's roadways with the exit widening): back at the design width (v1) it finishes."""
    narrow_kept = drive("mixed", 1, seed, {"design_width_after_junction": False}, "MineNav-v3")
    assert narrow_kept["failures"]["collision"] == [seed]
    assert drive("mixed", 1, seed, {}, "MineNav-v3")["finished"] == 1.0


def test_exit_widening_validates() -> None:
    with pytest.raises(ValueError, match="exit_widening must be a finite number >= 0"):
        gym.make(mine_nav_env.ENV_ID, roadway={"exit_widening": -1.0})


def test_there_are_eight_or_more_hand_made_scenarios() -> None:
    assert len(SCENARIOS) >= 8
    names = {load_scenario(p).name for p in SCENARIOS}
    assert {"y_left_40", "y_right_50", "crosscut_slashed_right", "narrow_rough", "s_bend", "wide_turn"} <= names


def test_the_test_set_holds_ten_or_more_files_unlike_the_validation_files() -> None:
    assert len(TEST_SET) >= 10
    assert not {load_scenario(p).name for p in TEST_SET} & {load_scenario(p).name for p in SCENARIOS}


@pytest.mark.slow
@pytest.mark.parametrize("path", SCENARIOS + TEST_SET, ids=[f"{p.parent.name}/{p.stem}" for p in SCENARIOS + TEST_SET])
def test_the_oracle_drives_each_hand_made_scenario_to_its_goal(path: Path) -> None:
    """Every episode ends at the goal: none starts in contact either (v1's start noise keeps the
    footprint clear, in the narrow drifts too)."""
    result = drive(str(path), 4, 0, {})
    assert result["finished"] == 1.0, f"{path.name}: {result['failures']}"
