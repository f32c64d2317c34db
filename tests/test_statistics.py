"""Statistics over seeds (IQM, bootstrap intervals) and the comparison's curve table, plot and final table."""

import json
import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from mine_nav_tools.statistics import iqm, iqm_difference, iqm_estimate
from mine_nav_tools.training import curve_table, final_table, plot_curves


def test_the_iqm_is_the_mean_of_the_middle_half() -> None:
    assert iqm(np.arange(1.0, 9.0)) == 4.5  # 3, 4, 5, 6
    assert iqm(np.array([0.0, 0.5, 0.5, 100.0])) == 0.5  # an outlier seed does not move it


def test_intervals_degenerate_honestly() -> None:
    one = iqm_estimate([0.4])
    assert one.value == 0.4 and math.isnan(one.low) and math.isnan(one.high)
    assert np.allclose(iqm_estimate([0.7, 0.7, 0.7]), 0.7, rtol=0, atol=1e-12)


def test_a_clear_difference_is_significant_and_a_null_one_is_not() -> None:
    good, bad = [0.9, 0.85, 0.95, 0.9, 0.8], [0.1, 0.2, 0.15, 0.3, 0.1]
    assert iqm_difference(good, bad).significant and iqm_difference(good, bad).low > 0.4
    rng = np.random.default_rng(0)
    same = iqm_difference(rng.uniform(0, 1, 5), rng.uniform(0, 1, 5))
    assert same.low < 0.0 < same.high and not same.significant


@settings(max_examples=40, deadline=None)
@given(st.lists(st.floats(0.0, 1.0), min_size=2, max_size=8))
def test_the_estimate_and_its_interval_lie_within_the_seeds(values: list[float]) -> None:
    e = iqm_estimate(values)
    assert min(values) - 1e-12 <= e.low <= e.high <= max(values) + 1e-12
    assert min(values) - 1e-12 <= e.value <= max(values) + 1e-12


def _runs(tmp_path: Path, name: str, finals: list[float]) -> list[Path]:
    dirs = []
    for i, final in enumerate(finals):
        d = tmp_path / f"{name}-s{i}"
        d.mkdir()
        curve = [{"steps": s, "success_rate": final * s / 200, "mean_return": 10 * final * s / 200} for s in (100, 200)]
        (d / "eval_curve.json").write_text(json.dumps(curve))
        dirs.append(d)
    return dirs


def test_the_curve_table_and_plot_compare_the_observations_point_by_point(tmp_path: Path) -> None:
    runs = {"edges": _runs(tmp_path, "edges", [0.9, 0.8, 1.0]), "scan": _runs(tmp_path, "scan", [0.1, 0.2, 0.0])}
    table = curve_table(runs).splitlines()
    assert len(table) == 4 and table[2].startswith("| 100 | 0.45 ") and table[3].startswith("| 200 | 0.90 ")
    assert table[3].endswith("| yes |")
    assert curve_table({"a": runs["scan"], "b": runs["edges"]}).splitlines()[0].startswith("| steps | a: IQM")
    with pytest.raises(ValueError, match="two groups of runs, got 1"):
        curve_table({"edges": runs["edges"]})
    plot_curves(runs, tmp_path / "curves.png", "scratch")
    assert (tmp_path / "curves.png").stat().st_size > 10_000


def test_the_final_table_gives_the_baselines_each_groups_iqm_and_the_difference() -> None:
    baselines = {"pid": {"turn": 0.98, "stope": 1.0}, "oracle": {"turn": 1.0, "stope": 1.0}}
    groups = {
        "edges": {"turn": [0.9, 0.8, 1.0, 0.9], "stope": [0.5, 0.5, 0.5, 0.5]},
        "scan": {"turn": [0.1, 0.2, 0.0, 0.1], "stope": [0.4, 0.6, 0.5, 0.5]},
    }
    rows = final_table(baselines, groups).splitlines()
    assert rows[0] == "| scenario | pid | oracle | edges: IQM (n = 4) | scan: IQM | edges - scan |"
    turn = rows[2].split(" | ")
    assert turn[:3] == ["| turn", "0.98", "1.00"] and turn[3].startswith("0.90 [") and turn[4].startswith("0.10 [")
    assert turn[5].startswith("0.80 [") and turn[5].endswith("(significant) |")
    stope = rows[3].split(" | ")
    assert stope[3] == "0.50 [0.50, 0.50]" and stope[5].startswith("0.00 [") and "significant" not in stope[5]
    with pytest.raises(ValueError, match="two groups of policies, got 1"):
        final_table(baselines, {"edges": groups["edges"]})
    with pytest.raises(ValueError, match="same scenarios"):
        final_table({"pid": {"turn": 1.0}}, groups)


@pytest.mark.slow
def test_a_comparison_reuses_its_finished_runs_and_refuses_runs_of_other_settings(tmp_path: Path, monkeypatch) -> None:
    import agents.ppo
    from mine_nav_tools.experiments import ExperimentError
    from mine_nav_tools.training import compare, parse

    tiny = [
        "compare", "--policy", "scratch", "--seeds", "0", "--timesteps", "256", "--eval-freq", "256",
        "--n-envs", "1", "--ppo-n-steps", "128", "--ppo-batch-size", "64", "--scenarios", "straight",
        "--report-tiers", "families", "--report-families", "straight", "--report-episodes", "1", "--eval-episodes", "1",
        "--no-progress", "--out", str(tmp_path),
    ]  # fmt: skip
    compare(parse(tiny))
    runs = tmp_path / "compare"
    models = {run: (runs / run / "final" / "model.zip").read_bytes() for run in ("edges-s0", "scan-s0")}
    (runs / "report.md").unlink()
    monkeypatch.setattr(agents.ppo, "train", lambda **_: pytest.fail("a finished run was trained again"))
    compare(parse(tiny))
    assert "| edges - scan |" in (runs / "report.md").read_text()
    assert models == {run: (runs / run / "final" / "model.zip").read_bytes() for run in models}
    with pytest.raises(ExperimentError, match=r"edges-s0 holds a run of other settings \(steps \(256 < 512\)\)"):
        compare(parse([*tiny, "--timesteps", "512"]))
    with pytest.raises(ExperimentError, match=r"other settings \(ppo\)"):
        compare(parse([*tiny, "--ppo-gamma", "0.95"]))
