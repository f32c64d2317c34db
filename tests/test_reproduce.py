import json
import math
from pathlib import Path

import pytest

from mine_nav_tools import reproduce


@pytest.mark.slow
def test_reproduction_meets_the_paper_targets(tmp_path: Path, capsys) -> None:
    out = reproduce.main(
        ["--frames", "8", "--poses", "20", "--json", str(tmp_path / "r.json"), "--plots", str(tmp_path)]
    )
    scenes = out["scenes"]
    assert set(scenes) == set(reproduce.SCENES.values())
    for family, r in scenes.items():
        assert r["reliability"] >= 0.96, family
        for k in ("parallelism", "heading_fit", "inlier_share"):
            assert 0.0 <= r[k] <= 1.0
        assert math.isclose(
            r["reliability"], (r["parallelism"] + r["heading_fit"] + r["inlier_share"]) / 3, rel_tol=1e-6
        )
    for family in ("straight", "turn", "intersection"):
        assert scenes[family]["distance_rms_cm"] <= 5.0 and scenes[family]["angle_rms_deg"] <= 1.0
    assert json.loads((tmp_path / "r.json").read_text())["scenes"]["stope"]["detection"]["poses"] == 20
    assert len(list(tmp_path.glob("fig3_*.png"))) == 6
    printed = capsys.readouterr().out
    assert "nan" not in printed, "the paper's columns come from the shipped tables"
    assert "97.72" in printed, "Table 1, scene (a): the paper's reliability"


def test_paper_tables_ship_with_the_package_and_a_bad_path_is_named(tmp_path: Path) -> None:
    assert reproduce.TABLES.is_relative_to(Path(reproduce.__file__).parent)
    assert "doi" in json.loads(reproduce.TABLES.read_text())["source"]
    with pytest.raises(SystemExit, match=r"nowhere\.json"):
        reproduce.main(["--frames", "1", "--poses", "1", "--paper", str(tmp_path / "nowhere.json")])
