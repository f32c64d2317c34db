"""Fingerprints of what the simulator and the controllers do, to check that a refactoring changes nothing.

    python -m mine_nav_tools.fingerprint [--steps 200] [--json out.json]
    python -m mine_nav_tools.fingerprint --against out.json   # exit 1, naming what differs

Each line is the SHA-256 of a stream: the roadways each family generates, every env version's
observations, rewards and ground truth along drives of the oracle, and the PID follower's actions
(with its memory) along its own drives. Equal digests before and after a change mean the change is
bitwise neutral for those streams; a digest that differs names the stream to look at.
"""

from __future__ import annotations

import hashlib
import json
import sys
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

from mine_nav_common.cli import ArgumentParser

SCENARIO_DIR = Path(__file__).resolve().parent.parent / "scenarios"
INFO_KEYS = ("progress", "lateral_error", "heading_error", "collision", "success", "off_route", "stalled", "clearance")


def _update(h: Any, value: Any) -> None:
    if isinstance(value, dict):
        for k in sorted(value):
            h.update(k.encode())
            _update(h, value[k])
    elif isinstance(value, np.ndarray):
        h.update(np.ascontiguousarray(value).tobytes())
    else:
        h.update(repr(value).encode())


def _drive(env: gym.Env, act: Callable[[Any, dict], np.ndarray], seed: int, steps: int, extra=None) -> str:
    """The digest of one drive: every observation, reward, flag and ``INFO_KEYS`` value."""
    h = hashlib.sha256()
    obs, info = env.reset(seed=seed)
    for _ in range(steps):
        action = act(obs, info)
        obs, reward, term, trunc, info = env.step(action)
        for value in (action, obs, reward, term, trunc, {k: info[k] for k in INFO_KEYS}):
            _update(h, value)
        if extra is not None:
            _update(h, extra())
        if term or trunc:
            obs, info = env.reset()
    return h.hexdigest()


def streams(steps: int) -> Iterator[tuple[str, str]]:
    """(name, digest) of every stream."""
    import mine_nav_env
    from agents import EDGES_ONLY, OracleFollower, PIDFollower
    from mine_nav_env import FAMILIES, EnvConfig, generate
    from mine_nav_env.config import VERSIONS, env_id

    files = sorted(str(p) for p in SCENARIO_DIR.glob("*.yaml"))
    for version in VERSIONS:
        roadway = EnvConfig.from_options({}, version).roadway
        for family in FAMILIES:
            h = hashlib.sha256()
            for seed in range(5):
                sc = generate(family, np.random.default_rng(seed), roadway)
                _update(h, {"walls": np.concatenate(sc.walls), "route": sc.route, "start": np.array(sc.start)})
                _update(h, [(j.s, int(j.command), j.mouths()) for j in sc.junctions])
            yield f"generate v{version} {family}", h.hexdigest()
    for version in VERSIONS:
        for observation, extra in (("edges", {}), ("scan", {"scan_state": True}), ("both", {"scan_beams": 90})):
            for scenario in (*FAMILIES, *files):
                env = gym.make(env_id(version), scenario=scenario, observation=observation, **extra)
                oracle = OracleFollower(env)

                def act(obs: Any, info: dict, oracle=oracle, env=env) -> np.ndarray:
                    if info["time"] == 0.0:
                        oracle.reset()
                    return oracle.act_info(obs, info)

                name = scenario if scenario in FAMILIES else "file " + Path(scenario).stem
                yield f"v{version} {observation} {name}", _drive(env, act, 1, steps)
    for version in sorted({3, mine_nav_env.LATEST_VERSION}):
        for observation, gains in (("both", None), ("edges", EDGES_ONLY)):
            for scenario in (*FAMILIES, *files):
                env = gym.make(env_id(version), scenario=scenario, observation=observation)
                pid = PIDFollower.for_env(env, gains)

                def act(obs: Any, info: dict, pid=pid) -> np.ndarray:
                    if info["time"] == 0.0:
                        pid.reset()
                    return pid.act(obs)

                name = scenario if scenario in FAMILIES else "file " + Path(scenario).stem
                yield f"pid v{version} {observation} {name}", _drive(env, act, 2, 4 * steps, pid.memory)


def main(argv: list[str] | None = None, prog: str | None = None) -> int:
    ap = ArgumentParser(prog=prog or "python -m mine_nav_tools.fingerprint", description=__doc__.split("\n\n")[0])
    ap.add_argument("--steps", type=int, default=200, help="steps of each oracle drive (the PID's: four times as many)")
    ap.add_argument("--json", type=Path, help="write the digests here")
    ap.add_argument("--against", type=Path, help="compare with digests written before; exit 1 if any differs")
    args = ap.parse_args(argv)
    old = json.loads(args.against.read_text()) if args.against else None
    digests: dict[str, str] = {}
    differ = []
    for name, digest in streams(args.steps):
        digests[name] = digest
        mark = "" if old is None else "  same" if old.get(name) == digest else "  DIFFERS"
        if mark == "  DIFFERS":
            differ.append(name)
        print(f"{digest[:16]}  {name}{mark}", flush=True)
    if args.json:
        args.json.write_text(json.dumps(digests, indent=1))
    if old is not None:
        missing = sorted(set(old) - set(digests))
        print(
            f"{len(digests) - len(differ)} of {len(digests)} streams the same; differ: {differ or 'none'}; "
            f"missing: {missing or 'none'}"
        )
        return 1 if differ or missing else 0
    return 0


if __name__ == "__main__":
    sys.exit(main())
