"""Train a PPO navigation policy on MineNav and compare it with the PID follower (the main job).

    python train.py                      # the main job: edges policy on mixed roadways, then the report
    python train.py --help               # every option (also ``mine-nav train`` / ``mine-nav compare``)

The code lives in ``mine_nav_tools.training``, so that the installed ``mine-nav`` command has it too.
"""

from mine_nav_tools.training import main, parse

__all__ = ["main", "parse"]

if __name__ == "__main__":
    main()
