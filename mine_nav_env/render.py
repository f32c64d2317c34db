"""Top-down drawing of a ``Snapshot`` with pygame: the only module that imports a drawing library."""

from __future__ import annotations

import os

import numpy as np

from .sim.vehicle import body_corners
from .sim.world import Snapshot

BACKGROUND = (28, 28, 32)
ROCK = (150, 140, 120)
ROUTE = (70, 110, 200)
FRONT = (240, 190, 40)
REAR = (220, 130, 30)
POINTS = (90, 200, 255)
EDGES = (60, 230, 120)
SENSOR = (255, 255, 255)


class Renderer:
    """Draws snapshots into a ``size`` px square view centred on the loader, ``scale`` px/m."""

    def __init__(self, size: int = 600, scale: float = 12.0, human: bool = False, fps: float = 10.0) -> None:
        if not human:
            os.environ.setdefault("SDL_VIDEODRIVER", "dummy")
        import pygame

        self._pg = pygame
        self.size, self.scale, self.human, self.fps = size, scale, human, fps
        pygame.display.init()
        if human:
            self.window = pygame.display.set_mode((size, size))
            pygame.display.set_caption("MineNav")
            self.clock = pygame.time.Clock()
        self.surface = pygame.Surface((size, size))

    def _to_px(self, pts: np.ndarray, centre: tuple[float, float]) -> np.ndarray:
        p = (np.asarray(pts, dtype=np.float64) - centre) * self.scale
        return np.column_stack([self.size / 2 + p[:, 0], self.size / 2 - p[:, 1]])

    def draw(self, snap: Snapshot) -> np.ndarray:
        """Draw one frame; return it as an (H, W, 3) uint8 array (and show it in human mode)."""
        pg = self._pg
        surf = self.surface
        surf.fill(BACKGROUND)
        centre = (snap.front[0], snap.front[1])
        if len(snap.route) >= 2:
            pg.draw.lines(surf, ROUTE, False, self._to_px(snap.route, centre).tolist(), 1)
        segs = snap.walls
        a = self._to_px(segs[:, 0:2], centre)
        b = self._to_px(segs[:, 2:4], centre)
        visible = ~(((a < 0) & (b < 0)) | ((a > self.size) & (b > self.size))).any(axis=1)
        for p, q in zip(a[visible].tolist(), b[visible].tolist(), strict=False):
            pg.draw.line(surf, ROCK, p, q, 3)
        front_box, rear_box = snap.vehicle.boxes
        rear_colour = (255, 60, 60) if snap.collision else REAR
        pg.draw.polygon(surf, rear_colour, self._to_px(body_corners(snap.rear, rear_box), centre).tolist())
        pg.draw.polygon(surf, FRONT, self._to_px(body_corners(snap.front, front_box), centre).tolist())
        for p in self._to_px(snap.scan_points, centre).astype(int).tolist():
            surf.fill(POINTS, (p[0] - 1, p[1] - 1, 2, 2))
        for line in snap.edge_lines:
            pg.draw.line(surf, EDGES, *self._to_px(line, centre).tolist(), 3)
        sx, sy = self._to_px(np.array([snap.sensor[:2]]), centre)[0]
        pg.draw.circle(surf, SENSOR, (int(sx), int(sy)), 3)
        if self.human:
            self.window.blit(surf, (0, 0))
            pg.event.pump()
            pg.display.flip()
            self.clock.tick(self.fps)
        return np.transpose(pg.surfarray.array3d(surf), (1, 0, 2)).copy()

    def close(self) -> None:
        if self.human:
            self._pg.display.quit()
