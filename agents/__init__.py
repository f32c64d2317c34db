"""Controllers for ``MineNav``: a PID roadway follower, PPO policies, and evaluation.

Agents use only the environment's public API (observations, actions, ``info``, ``config``).
"""

from .pid import FollowMode, OracleFollower, PIDFollower, PIDGains

__all__ = ["FollowMode", "OracleFollower", "PIDFollower", "PIDGains"]
