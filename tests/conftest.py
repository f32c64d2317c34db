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
