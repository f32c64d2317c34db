"""``agents.tune_pid``: random search over the PID's gains on generated families."""

import json
from pathlib import Path

import pytest

from agents.pid import BlindTurn, PIDGains
from agents.tune_pid import TUNING_SEED, candidates, changed_flags, main


def test_candidates_start_with_todays_gains_and_draw_within_the_space() -> None:
    space = {"loop": {"kp": (0.2, 0.3)}, "shield": {"margin": (0.1, 0.2)}}
    sets = candidates(5, space, seed=0)
    assert sets[0] == PIDGains() and len(set(sets)) == 5
    assert all(0.2 <= g.loop.kp <= 0.3 and 0.1 <= g.shield.margin <= 0.2 for g in sets[1:])
    assert candidates(5, space, seed=0) == sets, "the draws are the seed's"


def test_changed_flags_set_the_same_gains_through_the_command_line() -> None:
    from mine_nav_common.cli import ArgumentParser
    from mine_nav_common.options import add_config_arguments, config_from_arguments

    gains = PIDGains().replace(loop={"kp": 0.354}, plan={"turn_radius": 11.85}, blind={"mode": BlindTurn.PLAN})
    flags = changed_flags(gains)
    assert flags == ["--pid-loop-kp 0.354", "--pid-plan-turn-radius 11.85", "--pid-blind-mode plan"]
    assert changed_flags(PIDGains()) == []
    ap = ArgumentParser()
    add_config_arguments(ap, PIDGains, "pid")
    args = ap.parse_args(" ".join(flags).split())
    assert config_from_arguments(args, PIDGains, "pid") == gains


@pytest.mark.slow
def test_the_search_ranks_candidates_and_writes_them(tmp_path: Path, capsys) -> None:
    out = tmp_path / "tune.json"
    rows = main(
        ["--candidates", "2", "--episodes", "1", "--families", "straight", "--workers", "1", "--json", str(out)]
    )
    assert sorted(r["candidate"] for r in rows) == [0, 1]
    assert rows[0]["result"]["score"] >= rows[1]["result"]["score"]
    assert json.loads(out.read_text())["rows"][0]["candidate"] == rows[0]["candidate"]
    printed = capsys.readouterr().out
    assert f"seeds {TUNING_SEED}+" in printed and "as flags of evaluate" in printed
    with pytest.raises(SystemExit):
        main(["--families", "stright"])
