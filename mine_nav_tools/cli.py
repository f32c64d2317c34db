"""``mine-nav``: one command line for the project's tools (each also runs as its own module).

mine-nav COMMAND [ARGS...]        mine-nav COMMAND --help
"""

from __future__ import annotations

import argparse
import importlib
import sys

from mine_nav_common.cli import ArgumentParser

# command -> (module whose main(argv) runs it, what it does, an example)
COMMANDS: dict[str, tuple[str, str, str]] = {
    "train": (
        "mine_nav_tools.training",
        "train a PPO policy on MineNav and compare it with the PID follower (python train.py)",
        "mine-nav train --observation scan --timesteps 200000 --seed 1",
    ),
    "compare": (
        "mine_nav_tools.training",
        "observations compared over several seeds: learning curves and every tier, with intervals",
        "mine-nav compare --policy scratch --seeds 0,1,2,3,4 --timesteps 3000000",
    ),
    "evaluate": (
        "agents.evaluate",
        "scripted evaluation of controllers on scenario families or files",
        "mine-nav evaluate --controller pid --controller oracle --scenario-file scenarios/*.yaml --episodes 10",
    ),
    "replay": (
        "detector.replay",
        "run the edge detector over a recorded laser log (CARMEN, g2o, ROS bags, CSV) and report",
        "mine-nav replay killian.g2o.zip --design-width 1.5 6 --plot killian.png",
    ),
    "reproduce": (
        "mine_nav_tools.reproduce",
        "Bi, Duan & Ren (2020), Tables 1-3, on the simulator's six scene families",
        "mine-nav reproduce --sweep --plots out/ --json out/figures.json",
    ),
    "openings": (
        "mine_nav_tools.openings",
        "judge the openings detector against the generator's junctions",
        "mine-nav openings --poses 200 --plots out/",
    ),
    "drivability": (
        "agents.drivability",
        "can the loader take the generated roadways? the ground-truth oracle drives many of them",
        "mine-nav drivability --episodes 300 --roadway '{\"width\": 4.0}'",
    ),
    "show": (
        "mine_nav_env.show",
        "draw a scenario file, DXF plan or family (walls, route, commands, start footprint, goal, problems) and drive it",
        "mine-nav show scenarios/y_left_40.yaml --drive pid --gif y_left_40.gif",
    ),
    "tune-pid": (
        "agents.tune_pid",
        "random search over the PID follower's gains on generated families, at training seeds",
        "mine-nav tune-pid --candidates 48 --episodes 20 --json tune_pid.json",
    ),
}


def main(argv: list[str] | None = None) -> None:
    argv = sys.argv[1:] if argv is None else list(argv)
    listing = "\n".join(
        f"  {name:12s} {what}\n  {'':12s}   e.g. {example}" for name, (_, what, example) in COMMANDS.items()
    )
    ap = ArgumentParser(
        prog="mine-nav",
        description="Reactive navigation of articulated mining loaders: the project's tools.",
        epilog=f"commands:\n{listing}\n\n'mine-nav COMMAND --help' shows a command's own options.",
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    ap.add_argument("command", choices=list(COMMANDS), metavar="COMMAND", help="one of: " + ", ".join(COMMANDS))
    ap.add_argument("args", nargs=argparse.REMAINDER, help="the command's own arguments")
    if not argv:
        ap.print_help()
        ap.exit(2)
    ns = ap.parse_args(argv[:1])
    module_name, _, _ = COMMANDS[ns.command]
    module = importlib.import_module(module_name)
    rest = argv[1:]
    prog = f"mine-nav {ns.command}"
    status = module.main([ns.command, *rest] if module_name == "mine_nav_tools.training" else rest, prog=prog)
    if isinstance(status, int) and status:
        sys.exit(status)


if __name__ == "__main__":
    main()
