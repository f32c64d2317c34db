"""Drive one scenario with the PID follower, print the episode result, optionally save frames.

python -m agents.demo --scenario intersection --seed 3 --png docs/sim.png --png-step 90 --gif docs/drive.gif
"""

from __future__ import annotations

from pathlib import Path

import gymnasium as gym
import numpy as np

from mine_nav_common.cli import ArgumentParser
from mine_nav_env import ENV_ID  # importing mine_nav_env registers the env

from .pid import PIDFollower


def main(argv: list[str] | None = None, prog: str | None = None) -> dict:
    ap = ArgumentParser(prog=prog or "python -m agents.demo", description=__doc__.split("\n\n")[0])
    ap.add_argument("--scenario", default="intersection")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--png", type=Path, help="save the frame at --png-step")
    ap.add_argument("--png-step", type=int, default=60)
    ap.add_argument("--gif", type=Path, help="save every 2nd frame as an animated GIF")
    args = ap.parse_args(argv)
    render = args.png or args.gif
    env = gym.make(ENV_ID, scenario=args.scenario, observation="both", render_mode="rgb_array" if render else None)
    pid = PIDFollower.for_env(env)
    obs, info = env.reset(seed=args.seed)
    pid.reset()
    frames, steps, ret = [], 0, 0.0
    while True:
        obs, r, term, trunc, info = env.step(pid.act(obs))
        ret += r
        steps += 1
        if render and (steps % 2 == 0 or steps == args.png_step):
            frame = env.render()
            if args.gif and steps % 2 == 0:
                frames.append(frame[::2, ::2])
            if args.png and steps == args.png_step:
                import imageio.v2 as imageio

                args.png.parent.mkdir(parents=True, exist_ok=True)
                imageio.imwrite(args.png, frame)
        if term or trunc:
            break
    if args.gif and frames:
        import imageio.v2 as imageio

        args.gif.parent.mkdir(parents=True, exist_ok=True)
        imageio.mimsave(args.gif, frames, duration=0.2, loop=0)
    result = {
        "scenario": info["scenario"],
        "success": info["success"],
        "collision": info["collision"],
        "steps": steps,
        "time_s": round(info["time"], 1),
        "return": round(ret, 2),
        "progress_m": round(info["progress"], 1),
    }
    print(" ".join(f"{k}={v}" for k, v in result.items()))
    env.close()
    return result


if __name__ == "__main__":
    np.set_printoptions(precision=3)
    main()
