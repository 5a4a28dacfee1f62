"""Where in a world a round robot can be: a grid of cells reachable from a start point (numpy only, no pybullet).

    space = FreeSpace(world.geometry(), start=(x, y), clearance=0.15)
    space.cells            # (N, 2) centres of the reachable cells
    space.area             # m^2
    space.sample(rng, 40)  # (40, 2) points drawn uniformly among the reachable cells

A cell is open when its centre is farther than `clearance` from every box and cylinder of the geometry
(`World.geometry()`: static and moving shapes at their initial pose); the reachable cells are the open cells
connected (4-neighbourhood) to the cell of `start`. Connectivity from the start bounds any arena, square or not,
without knowing which boxes are its walls. Used for seed 003's exploration points (turtlebot3_dqn.envs.engine).
"""
from __future__ import annotations

import math

import numpy as np
from scipy import ndimage

DEFAULT_CELL = 0.05  # m


def obstacle_distance(points: np.ndarray, geometry: dict) -> np.ndarray:
    """Distance (m) from each (x, y) of `points` (N, 2) to the nearest box or cylinder of `geometry`; +inf when none."""
    pts = np.asarray(points, dtype=np.float64).reshape(-1, 2)
    best = np.full(len(pts), np.inf)
    for b in geometry.get("boxes", []):
        (cx, cy), (lx, ly), yaw = b["center"][:2], b["size"][:2], float(b.get("yaw", 0.0))
        c, s = math.cos(yaw), math.sin(yaw)
        dx, dy = pts[:, 0] - cx, pts[:, 1] - cy
        u, v = c * dx + s * dy, -s * dx + c * dy  # in the box's frame
        du = np.maximum(np.abs(u) - lx / 2, 0.0)
        dv = np.maximum(np.abs(v) - ly / 2, 0.0)
        best = np.minimum(best, np.hypot(du, dv))
    for cyl in geometry.get("cylinders", []):
        (cx, cy), r = cyl["center"][:2], float(cyl["radius"])
        best = np.minimum(best, np.maximum(np.hypot(pts[:, 0] - cx, pts[:, 1] - cy) - r, 0.0))
    return best


def reachable(open_: np.ndarray, seed: tuple[int, int]) -> np.ndarray:
    """The cells of the boolean grid `open_` 4-connected to the open cell `seed` (row, column)."""
    labels, _n = ndimage.label(open_)  # 4-connectivity
    return labels == labels[seed]


def _bounds(geometry: dict, start) -> tuple[float, float, float, float]:
    xs, ys = [start[0]], [start[1]]
    for b in geometry.get("boxes", []):
        (cx, cy), (lx, ly) = b["center"], b["size"]
        h = math.hypot(lx, ly) / 2
        xs += [cx - h, cx + h]
        ys += [cy - h, cy + h]
    for c in geometry.get("cylinders", []):
        (cx, cy), r = c["center"], c["radius"]
        xs += [cx - r, cx + r]
        ys += [cy - r, cy + r]
    return min(xs), max(xs), min(ys), max(ys)


class FreeSpace:
    def __init__(self, geometry: dict, start, clearance: float, cell: float = DEFAULT_CELL):
        self.cell = float(cell)
        x0, x1, y0, y1 = _bounds(geometry, start)
        pad = 2 * self.cell
        xs = np.arange(x0 - pad, x1 + pad + self.cell / 2, self.cell)
        ys = np.arange(y0 - pad, y1 + pad + self.cell / 2, self.cell)
        gx, gy = np.meshgrid(xs, ys, indexing="ij")
        centres = np.stack([gx.ravel(), gy.ravel()], axis=1)
        open_ = (obstacle_distance(centres, geometry) > clearance).reshape(gx.shape)
        i = int(np.argmin(np.abs(xs - start[0])))
        j = int(np.argmin(np.abs(ys - start[1])))
        if not open_[i, j]:
            raise ValueError(f"the start point ({start[0]:.2f}, {start[1]:.2f}) is within {clearance} m of an "
                             f"obstacle: no free space to reach from it")
        reach = reachable(open_, (i, j))
        if reach[0, :].any() or reach[-1, :].any() or reach[:, 0].any() or reach[:, -1].any():
            raise ValueError(f"the free space around ({start[0]:.2f}, {start[1]:.2f}) is not enclosed: the world "
                             f"has no closed walls around its start point")
        self.cells = centres[reach.ravel()]
        self.area = len(self.cells) * self.cell ** 2

    def sample(self, rng: np.random.Generator, n: int) -> np.ndarray:
        """`n` points uniform over the reachable cells (a uniform cell, then a uniform point inside it)."""
        idx = rng.integers(0, len(self.cells), size=n)
        jitter = rng.uniform(-self.cell / 2, self.cell / 2, size=(n, 2))
        return self.cells[idx] + jitter
