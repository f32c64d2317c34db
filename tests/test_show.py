"""The scenario viewer: ``python -m mine_nav_env.show``."""

import json
from pathlib import Path

import imageio.v2 as imageio
import numpy as np
import pytest
import yaml

from mine_nav_env import ENV_ID, VehicleConfig
from mine_nav_env.show import footprint, main, make_controller

SCENARIOS = Path(__file__).parents[1] / "scenarios"
RED = np.array([255, 0, 0])


def _red_pixels(path: Path) -> int:
    img = imageio.imread(path)[:, :, :3].astype(int)
    return int((np.abs(img - RED).sum(axis=2) < 60).sum())


def test_a_file_is_drawn_and_nothing_is_red(tmp_path: Path) -> None:
    out = tmp_path / "y.png"
    assert main([str(SCENARIOS / "y_left_40.yaml"), "--out", str(out)], log=lambda _: None) == 0
    img = imageio.imread(out)
    assert img.shape[0] > 300 and img.shape[1] > 500 and img[:, :, :3].std() > 10
    assert _red_pixels(out) == 0


def test_a_start_in_the_wall_is_drawn_in_red_and_exits_1(tmp_path: Path, capsys) -> None:
    bad = tmp_path / "bad.yaml"
    bad.write_text(
        yaml.safe_dump(
            {"walls": [[[-2, 2.5], [60, 2.5], [60, -2.5], [-2, -2.5], [-2, 2.5]]], "route": [[0, 0], [50, 0]]}
        )
    )
    out = tmp_path / "bad.png"
    assert main([str(bad), "--out", str(out)], log=lambda _: None) == 1
    assert "move it 4 m forward" in capsys.readouterr().err
    assert _red_pixels(out) > 500


def test_a_route_across_a_wall_is_drawn_with_that_wall_in_red_and_exits_1(tmp_path: Path, capsys) -> None:
    crossing = tmp_path / "crossing.yaml"
    walls = [[[0, 2.5], [60, 2.5]], [[0, -2.5], [60, -2.5]], [[30, -2.5], [30, 1.0]]]
    crossing.write_text(yaml.safe_dump({"walls": walls, "route": [[2, 0], [58, 0]]}))
    out = tmp_path / "crossing.png"
    assert main([str(crossing), "--out", str(out)], log=lambda _: None) == 1
    assert "route segment 0 crosses wall segment 2 (counted from 0)" in capsys.readouterr().err
    assert _red_pixels(out) > 100


def test_an_unreadable_file_exits_2_with_the_error(tmp_path: Path) -> None:
    with pytest.raises(SystemExit) as stop:
        main([str(tmp_path / "none.yaml")])
    assert stop.value.code == 2
    with pytest.raises(SystemExit):
        main(["nowhere.txt"])


def test_driving_a_family_writes_the_path_and_an_animation(tmp_path: Path) -> None:
    lines: list[str] = []
    gif = tmp_path / "drive.gif"
    code = main(
        [
            "straight",
            "--seed",
            "2",
            "--drive",
            "oracle",
            "--gif",
            str(gif),
            "--every",
            "40",
            "--out",
            str(tmp_path / "s.png"),
        ],
        log=lines.append,
    )
    assert code == 0 and lines[0].startswith("oracle: reached the goal")
    frames = imageio.mimread(gif)
    assert len(frames) >= 4 and not np.array_equal(frames[0], frames[-1])


def test_the_drive_takes_the_env_versions_settings(tmp_path: Path) -> None:
    """The T's wall across the heading is a branch wall in v3's openings finder, not in v2's (or
    the detector's defaults, which the viewer once drove with): the PID takes the T on v3 only."""
    outcomes = {}
    for version in ("3", "2"):
        lines: list[str] = []
        t_junction = [str(SCENARIOS / "t_junction_right.yaml"), "--drive", "pid", "--env-version", version]
        assert main([*t_junction, "--out", str(tmp_path / f"t{version}.png")], log=lines.append) == 0
        outcomes[version] = lines[0].split(" after")[0]
    assert outcomes == {"3": "pid: reached the goal", "2": "pid: collision"}


def test_a_policy_drives_the_version_it_was_trained_on(tmp_path: Path, v2_policy: Path, capsys) -> None:
    straight = ["straight", "--seed", "2", "--drive", f"ppo:{v2_policy}", "--out", str(tmp_path / "s.png")]
    with pytest.raises(SystemExit):
        main(straight, log=lambda _: None)
    assert f"trained on MineNav-v2, not {ENV_ID}" in capsys.readouterr().err
    lines: list[str] = []
    assert main([*straight, "--env-version", "2"], log=lines.append) == 0
    assert lines[0].startswith(f"ppo:{v2_policy}: reached the goal")


def test_controllers_come_from_the_entry_points_and_a_wrong_name_lists_them() -> None:
    with pytest.raises(
        ValueError, match=r"no controller 'pdi' \(did you mean 'pid'\?\); installed: \[.*'oracle', 'pid'.*'ppo'\]"
    ):
        make_controller("pdi", None)


def test_the_footprint_is_the_two_bodies_at_the_pose() -> None:
    v = VehicleConfig()
    front, rear = footprint((1.0, 2.0, np.pi / 2), v)
    np.testing.assert_allclose(front[:, 1].max(), 2.0 + v.front_overhang)
    np.testing.assert_allclose(rear[:, 1].min(), 2.0 - v.rear_overhang)
    np.testing.assert_allclose(np.ptp(front[:, 0]), v.width)


RECIPES = {
    "scratch-scan": ["--observation", "scan"],
    "scratch-edges": ["--observation", "edges"],
    "dagger-scan": ["--policy", "dagger", "--observation", "scan"],
    "dagger-edges": ["--policy", "dagger", "--observation", "edges"],
    "residual-edges": ["--policy", "residual", "--observation", "edges"],
}
"""``train.py``'s recipes: each builds its own observation (the scan's state, the mirror, the PID
beside a residual), which the viewer must rebuild from the policy's ``meta.json``."""
TINY = ["--timesteps", "256", "--n-envs", "2", "--checkpoint-freq", "256", "--eval-episodes", "1", "--no-progress"]
TINY_DAGGER = ["--dagger-iterations", "1", "--dagger-steps-per-iteration", "200", "--dagger-epochs", "1"]


@pytest.mark.slow
@pytest.mark.parametrize("recipe", RECIPES)
def test_every_recipes_policy_drives_through_the_viewer(recipe: str, tmp_path: Path) -> None:
    from agents.ppo import train
    from mine_nav_tools.training import parse, train_kwargs

    args = parse([*RECIPES[recipe], *TINY, *TINY_DAGGER, "--scenarios", "straight"])
    final = train(**train_kwargs(args, args.observation, 0, tmp_path / recipe, args.policy))
    lines: list[str] = []
    drive = ["straight", "--seed", "1", "--drive", f"ppo:{final}", "--out", str(tmp_path / "s.png")]
    assert main(drive, log=lines.append) == 0
    assert lines[0].startswith(f"ppo:{final}: ") and " after " in lines[0]


@pytest.mark.parametrize("model", sorted(p.name for p in (SCENARIOS.parent / "models").iterdir()))
def test_every_shipped_policy_drives_through_the_viewer(model: str, tmp_path: Path) -> None:
    lines: list[str] = []
    path = SCENARIOS.parent / "models" / model
    version = json.loads((path / "meta.json").read_text())["env_id"].split("-v")[1]
    drive = ["straight", "--seed", "1", "--drive", f"ppo:{path}", "--env-version", version]
    drive += ["--out", str(tmp_path / "s.png")]
    assert main(drive, log=lines.append) == 0
    assert lines[0].startswith(f"ppo:{path}: reached the goal")
