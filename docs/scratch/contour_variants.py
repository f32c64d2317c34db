"""The prototype of ``BlindTurn.CONTOUR`` and the variants tried beside it (README, blind turns).

    [VARS] python docs/scratch/contour_variants.py FAMILY_OR_FILE FIRST_SEED EPISODES

On the PID with ``blind_turn='plan'`` (the follower before), driven on ``observation='both'``:
OFF=1, that follower; HYBRID=1 NOCHAMFER=1 LQ=3 CLR=3.0, today's ``BlindTurn.CONTOUR`` (the
contour while the plan has no branch wall, unless the mouth was a chamfer's); HYBRID=1 alone,
the same with chamfers too; no HYBRID, the contour through every turn (START=always: from the
command on, else from the plan's laying); ARC=1, the most commanded-side arc of ARC_S m that keeps
ARC_C m from every return, in place of the contour's PID. Prints successes and failed seeds.
"""

import math
import os
import sys
from dataclasses import replace

import gymnasium as gym
import numpy as np

import mine_nav_env
from agents.evaluate import Controller, run_episode
from agents.pid import E, PIDFollower, PIDGains
from mine_nav_common.angles import wrap_angle

LQ = float(os.environ.get("LQ", "4"))  # look-ahead of the distance probe, ahead of the sensor
CLR = os.environ.get("CLR", "half")  # clearance: 'half' (half-width estimate) or metres
CONE = math.radians(float(os.environ.get("CONE", "5")))
START = os.environ.get("START", "open")  # 'open': when the PID would lay its plan; 'always'
HOLD = os.environ.get("HOLD", "aligned")
OFF = bool(os.environ.get("OFF"))
HYBRID = bool(os.environ.get("HYBRID"))
ARC = bool(os.environ.get("ARC"))
NOCHAMFER = bool(os.environ.get("NOCHAMFER"))
CHR = float(os.environ.get("CHR", "3"))
TURNED = float(os.environ.get("TURNED", "0"))  # deg: past this off the drift, the contour keeps the turn
MINSIGHT = int(os.environ.get("MINSIGHT", "1"))
SHIELD = bool(os.environ.get("SHIELD"))  # a collision shield on the final steering
SHIELD_M = float(os.environ.get("SHIELD_M", "0.2"))
SHIELD_T = float(
    os.environ.get("SHIELD_T", "2.0")
)  # branch-wall sightings that hand the turn to the plan  # a chamfer: walls beyond a mouth this many drift widths wide
ARC_S = float(os.environ.get("ARC_S", "6"))
ARC_C = float(os.environ.get("ARC_C", "2.0"))
ARC_M = float(os.environ.get("ARC_M", "0"))
ARC_N = int(os.environ.get("ARC_N", "41"))


class ContourPID(PIDFollower):
    def __init__(self, *a, angles=None, **k):
        super().__init__(*a, **k)
        self.angles = angles
        shield = replace(self.gains, shield_margin=SHIELD_M, shield_horizon=SHIELD_T)
        self._shielder = PIDFollower(shield, *a[1:], beam_angles=angles, **k)
        self.cos, self.sin = np.cos(angles), np.sin(angles)

    def reset(self):
        super().reset()
        self.contour = 0  # side being followed (+1 left, -1 right), 0 none

    def act(self, obs):
        action = self._choose(obs)
        if SHIELD:
            action = self._shield(obs, action)
        return action

    def _shield(self, obs, action):
        """The PID's own shield (``PIDGains.shield_margin`` SHIELD_M m, ``shield_horizon`` SHIELD_T s)."""
        o = np.asarray(obs["edges"], dtype=np.float64)
        ranges = np.asarray(obs["scan"], dtype=np.float64) * self.range_scale
        return self._shielder._shield(o, ranges, action)

    def _choose(self, obs):
        o = np.asarray(obs["edges"], dtype=np.float64)
        r = np.asarray(obs["scan"], dtype=np.float64) * self.range_scale
        command = int(np.argmax(o[E.command]))
        out = super().act(o)
        side = 1 if command == 0 else -1 if command == 2 else 0
        if OFF:
            return out
        if HYBRID:
            # follow the contour while the junction plan is the blind default (no branch wall taken)
            if self.plan is None or self._exit:
                self.contour = 0
                return out
            if self.contour == 0:
                self.contour = (
                    1 if (self.plan[-1] - self.plan[-2]) @ np.array([-self._drift[1][1], self._drift[1][0]]) > 0 else -1
                )
            d = self._drift[1]
            turned = abs(wrap_angle(self.pose[2] - math.atan2(d[1], d[0])))
            if TURNED and turned > math.radians(TURNED):
                self._committed = True  # the contour has begun the turn: it keeps it
            if not self._committed and (self._sightings >= MINSIGHT or (NOCHAMFER and self._proto_chamfer)):
                return out
        else:
            if side and (START == "always" or (self.plan is not None and not self._exit)):
                self.contour = side
            if self.contour and side == 0:
                # after the junction: hand back once both walls are aligned
                lv, rv = o[E.left_valid] > 0.5, o[E.right_valid] > 0.5
                al, ar = o[E.left_angle] * math.pi / 2, o[E.right_angle] * math.pi / 2
                if HOLD == "none" or (lv and rv and abs(0.5 * (al + ar)) < 0.15):
                    self.contour = 0
                    self.reset_loop()
            if not self.contour:
                return out
            self.plan = None
        s = self.contour
        articulation = o[E.articulation] * self.max_articulation
        if ARC:
            k = self._arc(r, s)
            if k is None:
                return out
            from agents.pid import articulation_for_curvature

            goal = articulation_for_curvature(k, self.l1, self.l2)
            goal = max(-self.gains.max_articulation, min(self.gains.max_articulation, goal))
            steer = max(-1.0, min(1.0, self.gains.k_articulation * (goal - articulation)))
            return np.array([steer, 2.0 * self.gains.slow_speed / self.max_speed - 1.0], dtype=np.float32)
        hit = r < self.range_scale * 0.999
        on_side = hit & (s * self.angles > CONE) & (np.abs(self.angles) < math.pi - CONE)
        if not on_side.any():
            return out
        px, py = r[on_side] * self.cos[on_side], r[on_side] * self.sin[on_side]
        d = float(np.min(np.hypot(px - LQ, py)))
        c = self.half_width if CLR == "half" else float(CLR)
        error = s * (d - c)
        steer, _ = self._pid(error, articulation, 0.0, True)
        return np.array([steer, 2.0 * self.gains.slow_speed / self.max_speed - 1.0], dtype=np.float32)

    def _refine(self, command, sighting):
        if sighting.walls and sighting.width > CHR * self.default_width:
            self._proto_chamfer = True
        super()._refine(command, sighting)

    def _lay_plan(self, *a, **k):
        super()._lay_plan(*a, **k)
        self._proto_chamfer = False
        self._committed = False

    def _arc(self, r, side):
        """The curvature, most to ``side``, of a front-axle arc of ARC_S m that keeps ARC_C m from every return
        and stays inside the scanned free space; None if none does."""
        hit = r < self.range_scale * 0.999
        off = self.sensor_ahead - self.l1
        P = np.stack([off + r[hit] * self.cos[hit], r[hit] * self.sin[hit]], axis=1)
        kmax = math.sin(self.gains.max_articulation) / (self.l1 * math.cos(self.gains.max_articulation) + self.l2)
        ks = np.linspace(kmax, -kmax, ARC_N) * side
        sv = np.arange(1.0, ARC_S + 1e-9, 0.5)
        inc = self.angles[1] - self.angles[0]
        c = min(ARC_C, self.half_width - ARC_M) if ARC_M > 0 else ARC_C
        for k in ks:
            if abs(k) < 1e-6:
                x, y = sv, 0.0 * sv
            else:
                x, y = np.sin(k * sv) / k, (1 - np.cos(k * sv)) / k
            # clearance
            d2 = (x[:, None] - P[None, :, 0]) ** 2 + (y[:, None] - P[None, :, 1]) ** 2
            if d2.min() < c * c:
                continue
            # inside what the scan saw
            bx, by = x - off, y
            b = np.arctan2(by, bx)
            rr = np.hypot(bx, by)
            idx = np.clip(np.round((b - self.angles[0]) / inc).astype(int), 0, len(r) - 1)
            inview = (b >= self.angles[0]) & (b <= self.angles[-1])
            if np.any(inview & (rr > r[idx])):
                continue
            return float(k)
        return None


def make(env, gains=None):
    b = PIDFollower.for_env(env, PIDGains(blind_turn="plan", shield_margin=0.0, **(gains or {})))
    return ContourPID(
        b.gains,
        range_scale=b.range_scale,
        max_speed=b.max_speed,
        max_articulation=b.max_articulation,
        dt=b.dt,
        default_width=b.default_width,
        axles=(b.l1, b.l2),
        sensor_ahead=b.sensor_ahead,
        angles=env.unwrapped.config.lidar.angles,
    )


def run(spec, first, n):
    kw = dict(observation="both")
    if spec.endswith((".yaml", ".dxf")):
        env = gym.make(mine_nav_env.ENV_ID, scenario=mine_nav_env.load_scenario(spec), **kw)
    else:
        env = gym.make(mine_nav_env.ENV_ID, scenario=spec, **kw)
    pid = make(env)
    ctrl = Controller("prototype", "both", pid.reset, lambda obs, info: pid.act(obs))
    ok, failed = 0, []
    for seed in range(first, first + n):
        e = run_episode(env, ctrl, seed)
        ok += e["success"]
        if not e["success"]:
            failed.append((seed, "C" if e["collision"] else "O" if e["off_route"] else "T"))  # T: time or stall
    return ok, failed


if __name__ == "__main__":
    spec, first, n = sys.argv[1], int(sys.argv[2]), int(sys.argv[3])
    ok, failed = run(spec, first, n)
    print(f"{os.path.basename(spec)}: {ok}/{n} failed {failed}", flush=True)
