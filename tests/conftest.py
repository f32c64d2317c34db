"""Shared test set-up."""

import json
import os
import shutil
from pathlib import Path

import pytest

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
