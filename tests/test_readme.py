"""The README stays a user's guide: short, its Python snippets run as printed, its links resolve."""

import re
from pathlib import Path

ROOT = Path(__file__).parents[1]
README = (ROOT / "README.md").read_text()


def test_the_readme_is_short() -> None:
    assert len(README.splitlines()) <= 400


def test_the_readme_python_snippets_run_as_printed(capsys) -> None:
    snippets = re.findall(r"```python\n(.*?)```", README, re.S)
    assert snippets
    namespace: dict = {}
    for code in snippets:
        exec(compile(code, "README.md", "exec"), namespace)  # in order, one namespace, as a reader would


def test_the_readme_links_resolve() -> None:
    links = [link for link in re.findall(r"\]\(([^)#]+)\)", README) if not link.startswith("http")]
    paths = re.findall(r"`((?:docs|scenarios|models|benchmarks)/[\w./-]+\.(?:md|yaml|png|gif|json))`", README)
    missing = [p for p in links + paths if not (ROOT / p).exists()]
    assert not missing, missing
