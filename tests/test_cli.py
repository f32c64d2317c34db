"""``mine-nav``: one command line whose commands are the modules' own entry points."""

import json
import tomllib
from pathlib import Path

import pytest

from mine_nav_tools.cli import COMMANDS, main

ROOT = Path(__file__).parents[1]


def test_the_console_script_is_declared() -> None:
    scripts = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["scripts"]
    assert scripts == {"mine-nav": "mine_nav_tools.cli:main"}


def test_the_overview_lists_every_command_with_an_example(capsys) -> None:
    with pytest.raises(SystemExit, match="0"):
        main(["--help"])
    out = capsys.readouterr().out
    for name, (_, what, example) in COMMANDS.items():
        assert what in out and example in out, name


def test_an_unknown_command_names_the_valid_ones(capsys) -> None:
    with pytest.raises(SystemExit, match="2"):
        main(["fly"])
    assert "invalid choice: 'fly'" in capsys.readouterr().err


@pytest.mark.parametrize("command", ["train", "compare"])
def test_training_commands_show_their_own_options(command: str, capsys) -> None:
    with pytest.raises(SystemExit, match="0"):
        main([command, "--help"])
    out = capsys.readouterr().out
    assert out.startswith(f"usage: mine-nav {command}") and "--ppo-learning-rate" in out


def test_evaluate_runs_through_the_command_line(tmp_path: Path, drift_file) -> None:
    f = drift_file()
    out = tmp_path / "e.json"
    main(["evaluate", "--controller", "oracle", "--scenario-file", str(f), "--episodes", "1", "--json", str(out)])
    assert json.loads(out.read_text())["results"]["drift"]["oracle"]["success_rate"] == 1.0
