"""Where the commanded branch's features place a junction turn's corner, and how the PID drives
with the true corner instead (README, "What the branch features can and cannot place").

    python docs/scratch/corner_estimates.py SEED EPISODES FAMILY_OR_FILE ...          # the table
    python docs/scratch/corner_estimates.py SEED EPISODES FAMILY_OR_FILE ... --true-corner [--shift M] [--radius M]

The true corner of a turn is where the route's legs cross: the lines through the route 12-16 m
before and after the junction's centre. Each estimate is measured along the loader's heading,
from the sensor pose's ground truth (``info["pose"]``). ``--true-corner`` gives the follower that
corner (moved ``--shift`` m along the drift) and the branch's true axis in place of its estimates,
with the turn rounded on ``--radius`` m (8; 0: a sharp corner, which pure pursuit cuts). It reaches into the follower's plan on purpose: an experiment, not
an interface. Two worker processes.
"""

from __future__ import annotations

import argparse
import glob
import math
from multiprocessing import Pool

import gymnasium as gym
import numpy as np

import mine_nav_env
from agents.evaluate import Controller, run_episode
from agents.pid import PIDFollower, PIDGains, Sighting
from mine_nav_env import EDGE_BRANCH_LAYOUT as E
from mine_nav_env.sim.geometry import pose_on_route


def true_corner(env: gym.Env, progress: float) -> tuple[np.ndarray, float] | None:
    """(corner, axis) of the next junction turn on the route after ``progress``, world frame; None without one."""
    scenario = env.unwrapped.scenario
    turns = [j for j in scenario.junctions if j.s > progress - 2.0 and j.command.name != "STRAIGHT"]
    if not turns:
        return None

    def at(q: float) -> np.ndarray:
        return np.array(pose_on_route(scenario.route, q, 0.0, 0.0)[:2])

    sj = turns[0].s
    a0, a1, b0, b1 = at(sj - 16.0), at(sj - 12.0), at(sj + 12.0), at(sj + 16.0)
    d, e = (a1 - a0) / np.linalg.norm(a1 - a0), (b1 - b0) / np.linalg.norm(b1 - b0)
    t = ((b0 - a1)[0] * e[1] - (b0 - a1)[1] * e[0]) / (d[0] * e[1] - d[1] * e[0])
    return a1 + t * d, math.atan2(e[1], e[0])


class TrueCornerPID(PIDFollower):
    """The PID follower whose junction plan takes the true corner (moved ``shift`` m) and axis."""

    env: gym.Env
    shift: float = 0.0
    info: dict | None = None

    @classmethod
    def on(cls, env: gym.Env, shift: float, radius: float = 8.0) -> TrueCornerPID:
        """The follower for ``env`` (its turns rounded on ``radius`` m), the corner moved ``shift`` m."""
        pid = cls.for_env(env, PIDGains(turn_radius=radius))
        pid.env, pid.shift = env, shift
        return pid

    def reset(self) -> None:
        super().reset()
        self.fixed = False

    def _lay_plan(self, offset: float, road_heading: float, side: float) -> None:
        super()._lay_plan(offset, road_heading, side)
        truth = true_corner(self.env, float(self.info["progress"]))
        if truth is None:
            return
        x, y, th = self.info["pose"]
        d = np.array([math.cos(th), math.sin(th)])
        rel = truth[0] + self.shift * d - np.array([x, y]) - self.l1 * d  # from the front axle
        self._corner = self._base = np.array([rel @ d, -rel[0] * d[1] + rel[1] * d[0]])
        self._axis, self._on_line, self.fixed = truth[1] - th, True, True
        self._replan()

    def _refine(self, command: int, sighting: Sighting) -> None:
        if not self.fixed:
            super()._refine(command, sighting)


def drive(job: tuple[str, list[int], float, float]) -> tuple[str, list[bool]]:
    scenario, seeds, shift, radius = job
    env = gym.make(mine_nav_env.ENV_ID, scenario=scenario)
    pid = TrueCornerPID.on(env, shift, radius)

    def act(obs: np.ndarray, info: dict) -> np.ndarray:
        pid.info = info
        return pid.act(obs)

    ctrl = Controller("pid-true-corner", "edges", pid.reset, act)
    return scenario, [run_episode(env, ctrl, seed)["success"] for seed in seeds]


def _point(sensor: np.ndarray, heading: float, bearing: float, rng: float, scale: float) -> np.ndarray:
    """World point of a (bearing / pi, range / scale) pair of the observation."""
    a = heading + bearing * math.pi
    return sensor + rng * scale * np.array([math.cos(a), math.sin(a)])


def estimates(job: tuple[str, list[int], float, float]) -> list[tuple]:
    """Rows (scenario, distance of the corner ahead of the sensor, near end, centre, centre line
    (NaN without a branch wall in view), each minus the true corner along the heading, m)."""
    scenario, seeds, _, _ = job
    env = gym.make(mine_nav_env.ENV_ID, scenario=scenario)
    pid = PIDFollower.for_env(env)
    scale = pid.range_scale  # the lidar's range, which scales the observation's lengths
    rows = []
    for seed in seeds:
        obs, info = env.reset(seed=seed)
        pid.reset()
        while True:
            truth = true_corner(env, float(info["progress"])) if np.argmax(obs[E.command]) != 1 else None
            if truth is not None and obs[E.branch_valid] > 0.5:
                x, y, th = info["pose"]
                d = np.array([math.cos(th), math.sin(th)])
                sensor = np.array([x, y]) + pid.sensor_ahead * d  # the lidar's mount ahead of the joint
                mouth = _point(sensor, th, obs[E.branch_bearing], obs[E.branch_range], scale)
                centre = float((mouth - truth[0]) @ d)
                half = 0.5 * obs[E.branch_width] * scale
                line = math.nan
                if obs[E.branch_axis_walls] > 0.5:
                    axis = th + obs[E.branch_axis] * math.pi
                    a = np.array([math.cos(axis), math.sin(axis)])
                    den = d[0] * a[1] - d[1] * a[0]
                    if abs(den) > 0.34:  # more than 20 deg off the drift, as the PID takes it
                        p = _point(sensor, th, obs[E.branch_line_bearing], obs[E.branch_line_range], scale)
                        line = float(((p - truth[0]) @ np.array([a[1], -a[0]])) / den)
                rows.append((scenario, float((truth[0] - sensor) @ d), centre - half, centre, line))
            obs, _, term, trunc, info = env.step(pid.act(obs))
            if term or trunc:
                break
    return rows


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("seed", type=int)
    ap.add_argument("episodes", type=int)
    ap.add_argument("scenarios", nargs="+", help="families or scenario files (globs allowed)")
    ap.add_argument("--true-corner", action="store_true")
    ap.add_argument("--shift", type=float, default=0.0)
    ap.add_argument("--radius", type=float, default=8.0, help="with --true-corner: the turn's rounding, m")
    args = ap.parse_args()
    names = [x for a in args.scenarios for x in (sorted(glob.glob(a)) if "*" in a else [a])]
    jobs = [
        (name, list(range(args.seed + k, args.seed + min(k + 10, args.episodes))), args.shift, args.radius)
        for name in names
        for k in range(0, args.episodes, 10)
    ]
    with Pool(2) as pool:
        if args.true_corner:
            done: dict[str, list[bool]] = {}
            for name, ok in pool.imap_unordered(drive, jobs):
                done.setdefault(name, []).extend(ok)
            for name in names:
                print(f"{name}: {100 * np.mean(done[name]):.0f} % of {len(done[name])}")
            return
        rows = [r for out in pool.imap_unordered(estimates, jobs) for r in out]
    print("| scenario | corner ahead, m | near end | centre | centre line | line in view |")
    print("|---|---|---|---|---|---|")
    for name in names:
        for lo, hi in ((12, 20), (8, 12), (4, 8), (0, 4)):
            q = np.array([r[1:] for r in rows if r[0] == name and lo <= r[1] < hi])
            if len(q) < 3:
                continue
            cells = []
            for v in q[:, 1:].T:
                v = v[np.isfinite(v)]
                med = np.median(v) if len(v) else math.nan
                cells.append(f"{med:+.1f} ± {np.median(np.abs(v - med)):.1f}" if len(v) else "-")
            seen = np.isfinite(q[:, 3]).mean()
            print(f"| {name.split('/')[-1]} | {lo}-{hi} ({len(q)}) | {' | '.join(cells)} | {100 * seen:.0f} % |")


if __name__ == "__main__":
    main()
