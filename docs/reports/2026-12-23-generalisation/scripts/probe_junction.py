"""What does a controller key on at a junction? One Y rebuilt with one factor changed at a time.

    python docs/reports/2026-12-23-generalisation/scripts/probe_junction.py CONTROLLER [--probe widening|dead-end]
        [--episodes 10] [--env-version N]

CONTROLLER is an ``agents.evaluate`` spec (``pid``, ``ppo:models/scan``, ...). Each variant of
``scenarios/y_left_40.yaml`` (a 5 m drift, a branch at 40 deg to the left taken by the route)
prints one letter per episode: S success, C collision, O off route, T stall, L time limit.
``widening``: the start, the route's radius, the rock corners, the turn's widening (section 1 of
the report); ``dead-end``: how far the drift straight on runs past the fork (section 3);
``command``: the same fork with the route turning into the branch or driving straight on, the
drift straight on long or ending in sight (does the controller read the command?).
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

import gymnasium as gym
import numpy as np
import shapely
from shapely.geometry import LineString
from shapely.ops import unary_union

from agents.evaluate import make_controller, run_episode
from mine_nav_env import env_id, scenario_from_dict

sys.path.insert(0, str(Path(__file__).parents[4] / "scenarios"))
import make_scenarios as ms  # the validation files' helpers

PROBES = {
    "widening": {
        "as the file (corners cut back 3 m, route radius 14 m, start 40 m before)": {},
        "start 20 m before the fork": {"start_x": 20.0},
        "route radius 6 m": {"radius": 6.0},
        "corners not cut back": {"cut": 0.0},
        "corners not cut back, the turn widened 2 m": {"cut": 0.0, "widen": 2.0},
        "corners cut back 3 m, the turn widened 2 m": {"widen": 2.0},
    },
    "dead-end": {
        **{f"drift straight on {t} m past the fork": {"through": float(t)} for t in (50, 45, 40, 35, 30, 25, 15)},
        "right Y (50 deg), drift straight on 50 m": {"angle": -50.0},
        "right Y (50 deg), drift straight on 15 m": {"angle": -50.0, "through": 15.0},
    },
    "command": {
        **{
            f"{'left' if turn else 'straight'} commanded, drift straight on {t} m past the fork": {
                "through": float(t),
                "turn": turn,
            }
            for turn in (True, False)
            for t in (50, 15)
        },
    },
}


def y_doc(angle=40.0, width=5.0, cut=3.0, radius=14.0, start_x=0.0, widen=0.0, through=50.0, turn=True) -> dict:
    """A Y-junction scenario document: the fork 40 m along a straight drift; the route takes the
    branch (``turn``) or drives straight on to 10 m before the drift's end."""
    fork = (40.0, 0.0)
    area = unary_union(
        [ms.drift([(-8, 0), (fork[0] + through, 0)], width), ms.drift([fork, ms.ahead(fork, angle, 35.0)], width)]
    )
    if cut > 0:
        area = area.buffer(cut).buffer(-cut)
    if not turn:
        route = [(start_x, 0.0), (fork[0] + through - 10.0, 0.0)]
        junctions = [{"s": round(fork[0] - start_x, 2), "command": "straight"}]
        return _doc(area, route, junctions)
    lead = radius * math.tan(math.radians(abs(angle)) / 2)
    route = [(start_x, 0.0), (fork[0] - lead, 0.0)]
    arc = ms.arc(route[-1], 0.0, radius, angle)
    route += [*arc, ms.ahead(arc[-1], angle, 20.0)]
    if widen > 0:  # mined out along the turn and 6 m beyond, as v3's generator did
        h = math.radians(angle)
        swept = np.vstack([route[1], *arc, np.array(arc[-1]) + 6.0 * np.array([math.cos(h), math.sin(h)])])
        area = unary_union([area, LineString(swept).buffer(0.5 * width + widen)])
    command = "left" if angle > 0 else "right"
    return _doc(area, route, [{"s": round(ms.length_to(route, fork), 2), "command": command}])


def _doc(area, route: list, junctions: list[dict]) -> dict:
    area = shapely.simplify(area, 0.02)
    walls = [np.round(shapely.get_coordinates(r), 3).tolist() for r in [area.exterior, *area.interiors]]
    return {"name": "y", "walls": walls, "route": np.round(np.array(route), 3).tolist(), "junctions": junctions}


LETTERS = {"success": "S", "collision": "C", "off_route": "O", "stall": "T", "timeout": "L"}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("controller")
    ap.add_argument("--probe", choices=list(PROBES), default="dead-end")
    ap.add_argument("--episodes", type=int, default=10)
    ap.add_argument("--env-version", type=int, default=None)
    args = ap.parse_args(argv)
    for name, change in PROBES[args.probe].items():
        scenario = scenario_from_dict(y_doc(**change), name)
        if args.controller.startswith("ppo:"):
            ctrl = make_controller(args.controller, None, policy_env_id=env_id(args.env_version))
            env = gym.make(
                env_id(args.env_version), scenario=scenario, observation=ctrl.observation, **ctrl.env_options
            )
        else:
            env = gym.make(env_id(args.env_version), scenario=scenario, observation="both")
            ctrl = make_controller(args.controller, env)
        print(f"{name:72s}", "".join(LETTERS[run_episode(env, ctrl, seed)["outcome"]] for seed in range(args.episodes)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
