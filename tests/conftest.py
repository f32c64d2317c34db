"""Shared test set-up."""

import json
import os
import shutil
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest
import yaml

os.environ.setdefault("SDL_VIDEODRIVER", "dummy")
os.environ.setdefault("MPLBACKEND", "Agg")


@pytest.fixture
def v2_policy(tmp_path: Path) -> Path:
    """A copy of the shipped ``models/scan`` whose meta says it was trained on ``MineNav-v2``."""
    old = tmp_path / "old"
    shutil.copytree(Path(__file__).parents[1] / "models" / "scan", old)
    meta = json.loads((old / "meta.json").read_text())
    (old / "meta.json").write_text(json.dumps({**meta, "env_id": "MineNav-v2"}))
    return old


@pytest.fixture(scope="session")
def v3_roadway():
    """The generator's settings of ``MineNav-v3`` (``V3_ROADWAYS``): the tests of particular
    generated layouts were written on them."""
    from mine_nav_env import EnvConfig

    return EnvConfig.from_options({}, 3).roadway


def drift(length: float = 35.0, half_width: float = 2.5, behind: float = 8.0, name: str = "drift") -> dict:
    """A straight drift as a scenario file's fields: the route from (0, 0) to (length, 0) m, the
    walls ``half_width`` either side, closed ``behind`` m behind the start and 10 m beyond the goal."""
    h, end = half_width, length + 10.0
    walls = [[[-behind, h], [end, h], [end, -h], [-behind, -h], [-behind, h]]]
    return {"name": name, "walls": walls, "route": [[0, 0], [length, 0]]}


@pytest.fixture(scope="session")
def drift_fields() -> Callable[..., dict]:
    """``drift_fields(length=35, half_width=2.5, behind=8, name="drift")``: a straight drift's fields."""
    return drift


@pytest.fixture
def drift_file(tmp_path: Path) -> Callable[..., Path]:
    """``drift_file(**drift_fields)``: a straight drift written to ``tmp_path/<name>.yaml``."""

    def write(**kwargs: Any) -> Path:
        data = drift(**kwargs)
        path = tmp_path / f"{data['name']}.yaml"
        path.write_text(yaml.safe_dump(data))
        return path

    return write
