"""Controllers for ``MineNav``: a PID roadway follower, PPO policies, and evaluation.

Agents use only the environment's public API (observations, actions, ``info``, ``config``).
"""

from .oracle import OracleFollower
from .pid import EDGES_ONLY, BlindTurn, FollowMode, PIDFollower, PIDGains

__all__ = ["EDGES_ONLY", "BlindTurn", "FollowMode", "OracleFollower", "PIDFollower", "PIDGains"]
