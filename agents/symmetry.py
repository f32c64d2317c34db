"""The task's left-right symmetry: the mirror image of an ``edges`` observation or of a ``scan``
that ends with the loader's state, and a policy that sees every turn of one hand as the mirror
image of a turn of the other.

The loader, the lidar, the detector and the roadway generator are symmetric under the reflection
y -> -y: a left turn seen in a mirror is a right turn, with every bearing, angle and lateral
offset negated and the left and right edges swapped; the lidar's beams, symmetric about its
heading, come in the reverse order. A policy behind ``CommandMirror`` only has to learn one turn;
it sees the other as its mirror image, and its steering is mirrored back. With
``MirrorStraight.OPEN_SIDE`` it also sees every straight-on stretch with the roomier half of the
scan on that turn's side, so a lone branch passed straight on, or a bend, comes in one hand only.
"""

from __future__ import annotations

from enum import StrEnum
from typing import Any

import gymnasium as gym
import numpy as np

from mine_nav_common.options import enum_value
from mine_nav_env import EDGE_BRANCH_LAYOUT as L
from mine_nav_env import STATE_LAYOUT as S
from mine_nav_env import ObservationMode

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
_SCAN_ARTICULATION = S.articulation - S.size  # the scan's state, counted from the end of the scan
_SCAN_LEFT, _, _SCAN_RIGHT = range(-S.size, 0)[S.command]


class MirrorTurn(StrEnum):
    """Which turn a policy sees in a mirror."""

    NONE = "none"
    """None: the policy sees the roadway as it is."""
    LEFT = "left"
    """Every left turn, shown as the mirror-image right turn."""
    RIGHT = "right"
    """Every right turn, shown as the mirror-image left turn."""


class MirrorStraight(StrEnum):
    """What the mirror does while the route command is straight on."""

    LATCH = "latch"
    """It stays as the last turn command left it."""
    OPEN_SIDE = "open_side"
    """It shows the half of the scan with more room (the larger sum of ranges, beams left of the
    heading against beams right of it) on the side of the turn it does not mirror: a function of
    the observation alone. At the end of a turn, once the command is straight on, the roomier side
    is the branch's, so the mirror stays as the turn left it. ``scan`` observations only. With a
    ``margin`` it changes hand only when the other half is roomier by more than the margin."""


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


def mirror_scan(obs: np.ndarray) -> np.ndarray:
    """The ``scan`` observation with ``scan_state`` (ranges, then ``STATE_LAYOUT``; any leading
    shape) of the mirror-image state: the ranges reversed, the articulation negated, left and right
    commands swapped. Exact for the full scan; a decimated one (``scan_beams``) mirrors exactly
    when its groups of beams are symmetric about the heading."""
    n = obs.shape[-1] - S.size
    if n < 1:
        raise ValueError(f"mirror_scan needs ranges followed by the {S.size} state values, got shape {obs.shape}")
    out = obs.copy()
    out[..., :n] = obs[..., n - 1 :: -1]
    out[..., _SCAN_ARTICULATION] = -obs[..., _SCAN_ARTICULATION]
    out[..., _SCAN_LEFT], out[..., _SCAN_RIGHT] = obs[..., _SCAN_RIGHT], obs[..., _SCAN_LEFT]
    return out


class MirrorLatch:
    """Whether the mirror is up: raised by a command for the ``mirrored`` turn, lowered by one for
    the other turn, and left as it is while the command is straight on. The command turns to
    straight on once the junction's centre is passed, mid-turn: a mirror that followed it would
    flip the world under the policy halfway round the corner. ``observation``: ``edges`` (v2's,
    with the branch) or ``scan`` (with ``scan_state``). ``straight``: while the command is
    straight on, hold (``latch``) or show the roomier side as the unmirrored turn's (``open_side``).
    ``margin`` (``open_side`` only, 0-1): the mirror changes hand only when the other half is the
    roomier by more than this share of the two halves' summed ranges, |R - L| / (R + L); the first
    choice of an episode takes the roomier half. With 0 it changes hand whenever the roomier half
    does, so on a straight drift at every crossing of the centre line, and a policy behind it
    sees only one side of the centre line and may learn to steer bang-bang across it."""

    def __init__(
        self,
        mirrored: MirrorTurn | str,
        observation: ObservationMode | str = ObservationMode.EDGES,
        straight: MirrorStraight | str = MirrorStraight.LATCH,
        margin: float = 0.0,
    ) -> None:
        mirrored = enum_value(MirrorTurn, mirrored, "mirror_turn")
        self.straight = enum_value(MirrorStraight, straight, "mirror_straight")
        if not 0.0 <= margin <= 1.0:
            raise ValueError(
                f"the open-side mirror's margin is a share of the scan's summed ranges, 0-1, got {margin!r}"
            )
        if margin and self.straight is not MirrorStraight.OPEN_SIDE:
            raise ValueError("a mirror margin is for mirror_straight='open_side'")
        self.margin = margin
        if mirrored is MirrorTurn.NONE:
            raise ValueError("MirrorLatch needs a turn to mirror: 'left' or 'right'")
        observation = enum_value(ObservationMode, observation, "observation")
        if observation is ObservationMode.BOTH:
            raise ValueError("MirrorLatch mirrors an 'edges' or a 'scan' observation, not 'both'")
        if observation is ObservationMode.EDGES:
            self._image, left, right = mirror_edges, _LEFT, _RIGHT
        else:
            self._image, left, right = mirror_scan, _SCAN_LEFT, _SCAN_RIGHT
        if self.straight is MirrorStraight.OPEN_SIDE and observation is not ObservationMode.SCAN:
            raise ValueError(
                "mirror_straight='open_side' compares the scan's two halves: it needs the 'scan' observation"
            )
        self._raise, self._lower = (left, right) if mirrored is MirrorTurn.LEFT else (right, left)
        self._mirrored = mirrored
        self.up = False
        self._chosen = False  # has the open side chosen in this episode yet?

    def reset(self) -> None:
        self.up = False
        self._chosen = False

    def show(self, obs: np.ndarray) -> np.ndarray:
        """The observation the policy sees (the latch moves on with ``obs``'s command)."""
        if obs[self._raise] > 0.5:
            self.up = True
        elif obs[self._lower] > 0.5:
            self.up = False
        elif self.straight is MirrorStraight.OPEN_SIDE:
            n = obs.shape[-1] - S.size
            half = n // 2  # the beams are in ascending bearing, right to left; an odd scan's middle one is dead ahead
            left, right = float(obs[n - half : n].sum()), float(obs[:half].sum())
            total = left + right
            roomier_right = (right - left) / total if total > 0.0 else 0.0  # in [-1, 1]
            if self._mirrored is MirrorTurn.LEFT:
                roomier_right = -roomier_right  # > 0: the mirror should be up
            if not self._chosen or abs(roomier_right) > self.margin:
                self.up = roomier_right > 0.0
        self._chosen = True
        return self._image(obs) if self.up else obs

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
    ``edges`` observation with the branch (``MineNav-v2``) or the ``scan`` with ``scan_state``.
    ``start_up``: the probability that an episode starts with the mirror up (drawn from the env's
    generator after its reset), so that what comes before the first turn command, such as a
    straight-on pass of a junction, is seen in both orientations; 0: down, as a driver starts.
    ``straight`` and ``margin``: ``MirrorLatch``'s."""

    def __init__(
        self,
        env: gym.Env,
        mirrored: MirrorTurn | str = MirrorTurn.RIGHT,
        start_up: float = 0.0,
        straight: MirrorStraight | str = MirrorStraight.LATCH,
        margin: float = 0.0,
    ) -> None:
        super().__init__(env)
        if not 0.0 <= start_up <= 1.0:
            raise ValueError(f"CommandMirror's start_up is a probability, 0-1, got {start_up!r}")
        self.start_up = start_up
        config = env.unwrapped.config
        if config.observation is ObservationMode.EDGES and env.observation_space.shape == (L.size,):
            observation = ObservationMode.EDGES
        elif config.observation is ObservationMode.SCAN and config.scan_state:
            observation = ObservationMode.SCAN
        else:
            raise ValueError(
                f"CommandMirror needs the {L.size}-value edges observation (v2, branch=True) or the scan "
                "with scan_state=True"
            )
        self.latch = MirrorLatch(mirrored, observation, straight, margin)

    def reset(self, **kwargs: Any) -> tuple[np.ndarray, dict[str, Any]]:
        obs, info = self.env.reset(**kwargs)
        self.latch.reset()
        if self.start_up:
            self.latch.up = bool(self.env.unwrapped.np_random.random() < self.start_up)
        return self.latch.show(obs), info

    def step(self, action: Any) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        obs, reward, terminated, truncated, info = self.env.step(self.latch.act(np.asarray(action, dtype=np.float32)))
        return self.latch.show(obs), reward, terminated, truncated, info
