"""The blind turn along a wall and the collision shield: the follower's parts that read the raw scan."""

from __future__ import annotations

import math

import numba
import numpy as np

from mine_nav_env import EDGE_BRANCH_LAYOUT as E
from mine_nav_env import LidarConfig, VehicleConfig

from .gains import BlindTurnGains, ShieldGains
from .loop import WallLoop

CONTOUR_CONE = math.radians(5.0)
"""``BlindTurn.CONTOUR`` reads the returns more than this off dead ahead and astern, rad."""
SHIELD_RATES = np.linspace(-1.0, 1.0, 9)
"""The articulation-rate actions the shield chooses among."""


class Beams:
    """The lidar's beams as the follower reads them: bearings (rad) and their cosines and sines."""

    def __init__(self, lidar: LidarConfig) -> None:
        self.angles = np.asarray(lidar.angles, dtype=np.float64)
        self.cos, self.sin = np.cos(self.angles), np.sin(self.angles)
        self.range_max = lidar.range_max

    def __len__(self) -> int:
        return self.angles.shape[0]


class ContourSteering:
    """``BlindTurn.CONTOUR``: the wall loop on the distance from a probe ahead to the turn's side wall.

    The probe lies ``probe`` m ahead of the sensor; its distance to the nearest return on that
    side (beams more than ``CONTOUR_CONE`` off dead ahead and astern) is held at ``clearance``.
    Where the wall bends away into a branch, the distance grows and the loader bends after it,
    whatever the branch's angle or its corner's rounding.
    """

    def __init__(self, gains: BlindTurnGains, beams: Beams, loop: WallLoop, slow_action: float) -> None:
        self.gains, self.beams, self.loop, self.slow_action = gains, beams, loop, slow_action

    def steer(self, ranges: np.ndarray, side: float, articulation: float, planned: np.ndarray) -> np.ndarray:
        """The action along the wall on ``side`` (1 left, -1 right) of a scan (m), at an
        articulation (rad); with no return on that side, ``planned`` stands."""
        b = self.beams
        wall = (
            (ranges < 0.999 * b.range_max)
            & (side * b.angles > CONTOUR_CONE)
            & (np.abs(b.angles) < math.pi - CONTOUR_CONE)
        )
        if not wall.any():
            return planned
        r = ranges[wall]
        distance = float(np.min(np.hypot(r * b.cos[wall] - self.gains.probe, r * b.sin[wall])))
        steer, _ = self.loop.step(side * (distance - self.gains.clearance), articulation, 0.0, True)
        return np.array([steer, self.slow_action], dtype=np.float32)


class CollisionShield:
    """The steering nearest the chosen one whose rollout keeps both bodies ``margin`` m from every
    return (``ShieldGains``); the chosen one itself when none does.

    The rollout drives the articulated kinematics for ``horizon`` s in ``ROLLOUT_STEP`` steps at a
    steady articulation rate (held at the joint's limit), from the front axle's pose now, compiled
    (``_shield``); the returns are where the scan saw them, so only walls in view are kept clear.
    """

    def __init__(self, gains: ShieldGains, beams: Beams, vehicle: VehicleConfig, sensor_ahead: float) -> None:
        self.gains, self.beams, self.vehicle = gains, beams, vehicle
        l1 = vehicle.front_axle_to_joint
        v, g = vehicle, gains
        # the kernel's constants, in one array (one argument to pass, not a dozen)
        self._params = np.array([
            beams.range_max, sensor_ahead - l1, round(g.horizon / ROLLOUT_STEP), ROLLOUT_STEP,
            v.max_articulation_rate, v.max_articulation, l1, v.rear_axle_to_joint, v.front_overhang,
            v.rear_overhang, 0.5 * v.width + g.margin, g.margin, v.max_speed,
        ])  # fmt: skip

    def check(self, o: np.ndarray, scan: np.ndarray, action: np.ndarray) -> np.ndarray:
        """``action`` for an ``edges`` observation ``o`` (float64) and its ``scan`` observation (ranges
        over the lidar's range, any float type), or the nearest clear one."""
        u, chosen = _check(o, scan, action, self.beams.cos, self.beams.sin, self._params, SHIELD_RATES)
        return action if u == chosen else np.array([u, action[1]], dtype=np.float32)


ROLLOUT_STEP = 0.2
"""The shield's rollout step, s."""


_SPEED, _ARTICULATION = E.speed, E.articulation


@numba.njit(cache=True)
def _check(o, scan, action, cos, sin, params, rates):
    """(the articulation-rate action to take, the one chosen): ``CollisionShield.check``'s reading
    of the observation and the action, then ``_shield``."""
    max_speed, limit = params[12], params[5]
    chosen = np.float64(action[0])
    commanded = 0.5 * (np.float64(action[1]) + 1.0) * max_speed
    speed = max(max(o[_SPEED], 0.0) * max_speed, 0.5 * commanded)
    return _shield(scan, cos, sin, params, chosen, rates, o[_ARTICULATION] * limit, speed), chosen


@numba.njit(cache=True)
def _shield(scan, cos, sin, params, chosen, rates, start, speed):
    """The articulation-rate action to take: ``chosen`` if its rollout keeps clear of the returns of
    ``scan`` (ranges / range_max; there may be more values after the beams') or there are none,
    else the nearest of ``rates`` whose rollout does (ties: the lower), else ``chosen`` itself. The
    returns go into the front axle's frame, the sensor ``offset`` m ahead (``params``:
    ``CollisionShield._params``)."""
    range_max, offset, steps, dt, max_rate, limit, l1, l2, ahead, behind, half, margin = params[:12]
    steps = int(steps)
    # only returns within reach of a body along any rollout can be hit: the front axle moves at
    # most speed * horizon, the joint lies l1 behind it, a body's corners within this of the joint
    reach = speed * dt * steps + l1 + math.hypot(max(ahead, behind) + margin, half) + 0.1
    px, py = np.empty(cos.shape[0]), np.empty(cos.shape[0])
    n = 0
    for i in range(cos.shape[0]):
        r = np.float64(scan[i]) * range_max
        if r < 0.999 * range_max:
            x, y = offset + r * cos[i], r * sin[i]
            if x * x + y * y <= reach * reach:
                px[n], py[n] = x, y
                n += 1
    if n == 0:
        return chosen
    px, py = px[:n], py[:n]
    grid = _grid(px, py)
    args = (grid, start, speed, steps, dt, max_rate, limit, l1, l2, ahead, behind, half, margin)
    if _rollout_clear(chosen, *args):
        return chosen
    for i in np.argsort(np.abs(rates - chosen), kind="mergesort"):
        if _rollout_clear(rates[i], *args):
            return rates[i]
    return chosen


GRID_CELL = 1.0
"""The side of the square cells the shield sorts the returns into, m."""


@numba.njit(cache=True)
def _grid(px, py):
    """The points sorted into square cells (``GRID_CELL``), so that a body's rollout looks only at
    the points near it: (x0, y0, nx, ny, start, gx, gy), the points of cell c = i * ny + j being
    ``gx[start[c]:start[c + 1]]``, ``gy[...]`` (copied in cell order: the search reads them in a row)."""
    x0, y0 = px.min(), py.min()
    nx = int((px.max() - x0) / GRID_CELL) + 1
    ny = int((py.max() - y0) / GRID_CELL) + 1
    cells = np.empty(px.shape[0], dtype=np.int64)
    counts = np.zeros(nx * ny + 1, dtype=np.int64)
    for k in range(px.shape[0]):
        c = int((px[k] - x0) / GRID_CELL) * ny + int((py[k] - y0) / GRID_CELL)
        cells[k] = c
        counts[c + 1] += 1
    start = np.cumsum(counts)
    fill = start[:-1].copy()
    gx, gy = np.empty(px.shape[0]), np.empty(px.shape[0])
    for k in range(px.shape[0]):
        m = fill[cells[k]]
        gx[m], gy[m] = px[k], py[k]
        fill[cells[k]] = m + 1
    return x0, y0, nx, ny, start, gx, gy


@numba.njit(cache=True)
def _box_hits(grid, jx, jy, c, s, lo, hi, half):
    """Does a return lie in the rectangle along (lo, hi) and across (-half, half) of the frame at
    (jx, jy) with heading (c, s) = (cos, sin)? Only the cells its bounding box covers are searched
    (``_grid``); the test is the same for every point searched."""
    xs = (jx + c * lo - s * half, jx + c * lo + s * half, jx + c * hi - s * half, jx + c * hi + s * half)
    ys = (jy + s * lo + c * half, jy + s * lo - c * half, jy + s * hi + c * half, jy + s * hi - c * half)
    x0, y0, nx, ny, start, gx, gy = grid
    eps = 0.01  # the box is widened a little: a point on its edge is searched too
    i0 = max(math.floor((min(xs) - eps - x0) / GRID_CELL), 0)
    i1 = min(math.floor((max(xs) + eps - x0) / GRID_CELL), nx - 1)
    j0 = max(math.floor((min(ys) - eps - y0) / GRID_CELL), 0)
    j1 = min(math.floor((max(ys) + eps - y0) / GRID_CELL), ny - 1)
    # a cell whose square lies wholly outside the box along or across it holds no point of it
    # (skipped; the slack covers rounding at the cells' edges)
    extent = 0.5 * GRID_CELL * (abs(c) + abs(s)) + 1e-6
    for i in range(i0, i1 + 1):
        for j in range(j0, j1 + 1):
            cell = i * ny + j
            if start[cell] == start[cell + 1]:
                continue
            dx, dy = x0 + (i + 0.5) * GRID_CELL - jx, y0 + (j + 0.5) * GRID_CELL - jy
            along = c * dx + s * dy
            if along + extent <= lo or along - extent >= hi or abs(-s * dx + c * dy) - extent >= half:
                continue
            for m in range(start[cell], start[cell + 1]):
                dx, dy = gx[m] - jx, gy[m] - jy
                along = c * dx + s * dy
                if lo < along < hi and abs(-s * dx + c * dy) < half:
                    return True
    return False


@numba.njit(cache=True)
def _rollout_clear(u, grid, start, speed, steps, dt, max_rate, limit, l1, l2, ahead, behind, half, margin):
    """Do both bodies keep clear of the returns (``grid``: in cells, m in the front axle's frame)
    while the loader drives ``steps`` steps of ``dt`` s at ``speed`` m/s and the articulation rate
    ``u`` times ``max_rate`` (held at the joint's ``limit``) from the articulation ``start`` (rad)?
    The front axle's pose follows the articulated kinematics (``VehicleConfig.heading_rate``,
    written out: compiled)."""
    x = y = th = 0.0
    gamma = start
    for _ in range(steps):
        rate = u * max_rate
        if abs(gamma + rate * dt) >= limit:
            rate = 0.0
        th_dot = (speed * math.sin(gamma) + l2 * rate) / (l1 * math.cos(gamma) + l2)
        x, y = x + speed * dt * math.cos(th), y + speed * dt * math.sin(th)
        th, gamma = th + th_dot * dt, gamma + rate * dt
        jx, jy = x - l1 * math.cos(th), y - l1 * math.sin(th)  # the joint
        if _box_hits(grid, jx, jy, math.cos(th), math.sin(th), 0.0, ahead + margin, half):
            return False  # the front body, ahead of the joint
        rear = th - gamma
        if _box_hits(grid, jx, jy, math.cos(rear), math.sin(rear), -behind - margin, 0.0, half):
            return False
    return True
