"""The task's left-right symmetry: the mirror image of an ``edges`` observation, and a policy that
sees every turn of one hand as the mirror image of a turn of the other.

The loader, the lidar, the detector and the roadway generator are symmetric under the reflection
y -> -y: a left turn seen in a mirror is a right turn, with every bearing, angle and lateral
offset negated and the left and right edges swapped. A policy behind ``CommandMirror`` only has to
learn one turn; it sees the other as its mirror image, and its steering is mirrored back.
"""

from __future__ import annotations

from enum import StrEnum
from typing import Any

import gymnasium as gym
import numpy as np

from mine_nav_common.options import enum_value
from mine_nav_env import EDGE_BRANCH_LAYOUT as L

_SWAP = [
    (L.left_valid, L.right_valid),
    (L.left_distance, L.right_distance),
    (L.left_angle, L.right_angle),
    (L.left_free_ahead, L.right_free_ahead),
]
_NEGATE = [
    L.left_angle, L.right_angle, L.centre_offset, L.centre_heading, L.articulation,
    L.branch_bearing, L.branch_axis, L.branch_line_bearing,
]  # fmt: skip
_LEFT, _STRAIGHT, _RIGHT = range(L.size)[L.command]


class MirrorTurn(StrEnum):
    """Which turn a policy sees in a mirror."""

    NONE = "none"
    """None: the policy sees the roadway as it is."""
    LEFT = "left"
    """Every left turn, shown as the mirror-image right turn."""
    RIGHT = "right"
    """Every right turn, shown as the mirror-image left turn."""


def mirror_edges(obs: np.ndarray) -> np.ndarray:
    """The ``edges`` observation (``EDGE_BRANCH_LAYOUT``, any leading shape) of the mirror-image state."""
    if obs.shape[-1] != L.size:
        raise ValueError(f"mirror_edges needs the {L.size}-value edges observation, got shape {obs.shape}")
    out = obs.copy()
    for a, b in _SWAP:
        out[..., a], out[..., b] = obs[..., b], obs[..., a]
    for i in _NEGATE:
        out[..., i] = -out[..., i]
    out[..., _LEFT], out[..., _RIGHT] = obs[..., _RIGHT], obs[..., _LEFT]
    return out


class MirrorLatch:
    """Whether the mirror is up: raised by a command for the ``mirrored`` turn, lowered by one for
    the other turn, and left as it is while the command is straight on. The command turns to
    straight on once the junction's centre is passed, mid-turn: a mirror that followed it would
    flip the world under the policy halfway round the corner."""

    def __init__(self, mirrored: MirrorTurn | str) -> None:
        mirrored = enum_value(MirrorTurn, mirrored, "mirror_turn")
        if mirrored is MirrorTurn.NONE:
            raise ValueError("MirrorLatch needs a turn to mirror: 'left' or 'right'")
        self._raise, self._lower = (_LEFT, _RIGHT) if mirrored is MirrorTurn.LEFT else (_RIGHT, _LEFT)
        self.up = False

    def reset(self) -> None:
        self.up = False

    def show(self, obs: np.ndarray) -> np.ndarray:
        """The observation the policy sees (the latch moves on with ``obs``'s command)."""
        if obs[self._raise] > 0.5:
            self.up = True
        elif obs[self._lower] > 0.5:
            self.up = False
        return mirror_edges(obs) if self.up else obs

    def act(self, action: np.ndarray) -> np.ndarray:
        """The policy's action in the roadway as it is (steering mirrored back while the mirror is up)."""
        if not self.up:
            return action
        out = np.array(action, dtype=np.float32, copy=True)
        out[0] = -out[0]
        return out


class CommandMirror(gym.Wrapper):
    """Shows the policy the mirror image of every ``mirrored`` turn (``MirrorLatch``), so that it
    only ever sees the other turn and straight on; its steering is mirrored back. Needs the
    ``edges`` observation with the branch (``MineNav-v2``)."""

    def __init__(self, env: gym.Env, mirrored: MirrorTurn | str = MirrorTurn.RIGHT) -> None:
        super().__init__(env)
        if env.observation_space.shape != (L.size,):
            raise ValueError(f"CommandMirror needs the {L.size}-value edges observation (v2, branch=True)")
        self.latch = MirrorLatch(mirrored)

    def reset(self, **kwargs: Any) -> tuple[np.ndarray, dict[str, Any]]:
        obs, info = self.env.reset(**kwargs)
        self.latch.reset()
        return self.latch.show(obs), info

    def step(self, action: Any) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        obs, reward, terminated, truncated, info = self.env.step(self.latch.act(np.asarray(action, dtype=np.float32)))
        return self.latch.show(obs), reward, terminated, truncated, info
