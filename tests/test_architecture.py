"""The layout of the house: which package may import what, checked on the source."""

import ast
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).parents[1]
PACKAGES = ("mine_nav_common", "detector", "mine_nav_env", "agents", "mine_nav_tools")
# What each package may not import (besides other packages' private names, which none may).
FORBIDDEN = {
    "mine_nav_common": {"detector", "mine_nav_env", "agents", "mine_nav_tools", "pymunk", "gymnasium", "torch"},
    "detector": {"mine_nav_env", "agents", "mine_nav_tools", "pymunk", "gymnasium", "pygame", "torch"},
    "mine_nav_env/sim": {"gymnasium", "pygame", "agents", "detector", "torch"},
    "mine_nav_env": {"agents", "mine_nav_tools", "torch", "stable_baselines3"},
}
DRAWING = {"pygame"}  # only mine_nav_env/render.py draws (matplotlib figures of tools are files, not windows)


def _imports(path: Path) -> list[tuple[str, list[str], int]]:
    """(module, imported names, line) of every import statement, relative ones resolved."""
    tree = ast.parse(path.read_text())
    package = ".".join(path.relative_to(ROOT).with_suffix("").parts[:-1])
    out = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            out += [(a.name, [], node.lineno) for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                parts = package.split(".")
                parts = parts[: len(parts) - node.level + 1]
                base = ".".join([*parts, base] if base else parts)
            out.append((base, [a.name for a in node.names], node.lineno))
    return out


def _sources(where: str) -> list[Path]:
    return sorted((ROOT / where).rglob("*.py"))


def test_no_package_imports_another_packages_private_names() -> None:
    offences = []
    for pkg in PACKAGES:
        for path in _sources(pkg):
            for module, names, line in _imports(path):
                top = module.split(".")[0]
                if top not in PACKAGES or top == pkg:
                    continue
                private = [p for p in module.split(".")[1:] if p.startswith("_")] + [
                    n for n in names if n.startswith("_")
                ]
                if private:
                    offences.append(f"{path.relative_to(ROOT)}:{line} imports {module} {names}")
    assert offences == []


@pytest.mark.parametrize("where", list(FORBIDDEN))
def test_dependencies_point_one_way(where: str) -> None:
    offences = []
    for path in _sources(where):
        if where == "mine_nav_env" and "sim" in path.relative_to(ROOT / where).parts[:1]:
            continue  # checked on its own, more strictly
        for module, _, line in _imports(path):
            if module.split(".")[0] in FORBIDDEN[where]:
                offences.append(f"{path.relative_to(ROOT)}:{line} imports {module}")
    assert offences == []


def test_only_the_renderer_imports_a_drawing_library() -> None:
    drawers = {
        str(path.relative_to(ROOT))
        for pkg in PACKAGES
        for path in _sources(pkg)
        if any(module.split(".")[0] in DRAWING for module, _, _ in _imports(path))
    }
    assert drawers == {"mine_nav_env/render.py"}


def test_detector_imports_without_the_simulator_or_rl_stack() -> None:
    code = (
        "import sys\n"
        "for name in ('pymunk', 'gymnasium', 'pygame', 'torch', 'shapely', 'stable_baselines3'):\n"
        "    sys.modules[name] = None  # importing any of them now fails\n"
        "import numpy as np, detector\n"
        "from detector.synthetic import corridor_scan\n"
        "r, a = corridor_scan(2.0, 3.0, 0.0)\n"
        "res = detector.detect(r, a, rng=1)\n"
        "print(round(res.left.distance, 2), round(res.right.distance, 2))\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT, check=False)
    assert out.returncode == 0, out.stderr
    assert out.stdout.split() == ["2.0", "3.0"]
