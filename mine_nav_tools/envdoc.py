"""Write ``docs/env.md`` from ``MineNavEnv``'s docstring, the env's specification, so the two never differ.

    python -m mine_nav_tools.envdoc [--out docs/env.md] [--check]

``--check`` exits 1 when the file is not what the docstring gives (the tests run it).
"""

from __future__ import annotations

import inspect
import re
import sys
from pathlib import Path

from mine_nav_common.cli import ArgumentParser

PREFACE = """# The environment: `MineNav`

`import mine_nav_env` registers `MineNav-v0` to `MineNav-v5` with Gymnasium; `mine_nav_env.ENV_ID` is
the newest. `gymnasium.make(ENV_ID, scenario=..., observation=..., **options)` builds one env,
`gymnasium.make_vec(ENV_ID, num_envs=N)` the native vector env (`MineNavVectorEnv`: N loaders in one
or more processes). What follows is the env class's docstring, its specification
(`help(mine_nav_env.MineNavEnv)` prints the same), written here by `python -m mine_nav_tools.envdoc`.

"""


RULE = re.compile(r"\s*=+( +=+)+\s*")
"""A line of an RST simple table's rules."""


def markdown(doc: str) -> str:
    """The docstring as Markdown: literals in backticks, each RST table (three rules) as preformatted text."""
    out, rules = [], 0
    for line in inspect.cleandoc(doc).splitlines():
        line = re.sub(r"``([^`]+)``", r"`\1`", line)
        indent = " " * (len(line) - len(line.lstrip()))
        if RULE.fullmatch(line):
            if rules == 0:
                out.append(f"{indent}```text")
            out.append(line)
            rules += 1
            if rules == 3:
                out.append(f"{indent}```")
                rules = 0
            continue
        out.append(line)
    return "\n".join(out) + "\n"


def render() -> str:
    from mine_nav_env import MineNavEnv

    doc = MineNavEnv.__doc__ or ""
    first, _, rest = doc.partition("\n")
    return PREFACE + f"{first.strip()}\n\n" + markdown(rest)


def main(argv: list[str] | None = None, prog: str | None = None) -> int:
    ap = ArgumentParser(prog=prog or "python -m mine_nav_tools.envdoc", description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", type=Path, default=Path(__file__).resolve().parents[1] / "docs" / "env.md")
    ap.add_argument("--check", action="store_true", help="exit 1 if the file differs from the docstring's")
    args = ap.parse_args(argv)
    text = render()
    if args.check:
        same = args.out.is_file() and args.out.read_text() == text
        print(f"{args.out}: {'up to date' if same else 'out of date: python -m mine_nav_tools.envdoc'}")
        return 0 if same else 1
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(text)
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
