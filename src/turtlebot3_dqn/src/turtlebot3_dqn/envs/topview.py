"""A top view of an in-process world as an RGB array (numpy only: no Qt, no matplotlib), for the Gymnasium
environment's `render_mode="rgb_array"`.

    view = TopView(world, robot_radius=0.105, size=256)
    frame = view.frame(sim, goal=(0.6, 0.0), goal_range=0.2)     # (256, 256, 3) uint8

The square image spans the bounding box of the world's shapes (World.geometry(): boxes and cylinders) with a small
margin, +y up. Static shapes are drawn once; the shapes of non-static models are drawn where their model is now
(Simulator.get_model_state), the goal as a disc of the goal range, the robot as a disc with a line to its front.
"""
from __future__ import annotations

import math

import numpy as np

from tb3_sim_bullet.transforms import pose_compose, pose_inverse, quat_from_yaw, yaw_from_quat

FLOOR = (235, 235, 235)
OBSTACLE = (90, 90, 90)
MOVING = (70, 110, 200)
GOAL = (60, 170, 60)
ROBOT = (220, 60, 40)
HEADING = (20, 20, 20)
POINT = (230, 170, 30)
MARGIN = 0.1  # m around the shapes' bounding box


def geometry_bounds(geometry: dict) -> tuple[float, float, float, float]:
    """(xmin, xmax, ymin, ymax) of the boxes (their corners) and cylinders of a World.geometry()."""
    xs, ys = [], []
    for b in geometry.get("boxes", []):
        (cx, cy), (lx, ly), yaw = b["center"], b["size"], float(b.get("yaw", 0.0))
        c, s = abs(math.cos(yaw)), abs(math.sin(yaw))
        hx, hy = 0.5 * (c * lx + s * ly), 0.5 * (s * lx + c * ly)
        xs += [cx - hx, cx + hx]
        ys += [cy - hy, cy + hy]
    for cyl in geometry.get("cylinders", []):
        (cx, cy), r = cyl["center"], float(cyl["radius"])
        xs += [cx - r, cx + r]
        ys += [cy - r, cy + r]
    if not xs:
        return -1.0, 1.0, -1.0, 1.0
    return min(xs), max(xs), min(ys), max(ys)


def _pose7(x: float, y: float, yaw: float) -> tuple:
    return (x, y, 0.0) + quat_from_yaw(yaw)


class TopView:
    """The raster of one world (see the module docstring); `frame(sim, ...)` draws the current scene."""

    def __init__(self, world, robot_radius: float, size: int = 256):
        if size < 16:
            raise ValueError(f"TopView: size must be >= 16 pixels, got {size}")
        geometry = world.geometry()
        x0, x1, y0, y1 = geometry_bounds(geometry)
        side = max(x1 - x0, y1 - y0) + 2 * MARGIN
        self.x0, self.y1 = 0.5 * (x0 + x1) - side / 2, 0.5 * (y0 + y1) + side / 2
        self.size, self.m_per_px = int(size), side / size
        centres = (np.arange(self.size) + 0.5) * self.m_per_px
        self._x = self.x0 + centres[None, :]  # (1, W): world x of each column
        self._y = self.y1 - centres[:, None]  # (H, 1): world y of each row
        self.robot_radius = float(robot_radius)
        moving = {m.name: m.pose for m in world.models if not m.static}
        self._moving: list[tuple[str, tuple, dict]] = []  # (model, shape pose in the model frame, shape)
        background = np.zeros((self.size, self.size), bool)
        for kind in ("boxes", "cylinders"):
            for shape in geometry.get(kind, []):
                model = shape.get("model")
                cx, cy, yaw = float(shape["center"][0]), float(shape["center"][1]), float(shape.get("yaw", 0.0))
                if model in moving:
                    local = pose_compose(pose_inverse(moving[model]), _pose7(cx, cy, yaw))
                    self._moving.append((model, local, dict(shape, kind=kind)))
                else:
                    background |= self._mask(dict(shape, kind=kind), cx, cy, yaw)
        self._background = np.empty((self.size, self.size, 3), np.uint8)
        self._background[:] = FLOOR
        self._background[background] = OBSTACLE

    def _mask(self, shape: dict, cx: float, cy: float, yaw: float) -> np.ndarray:
        dx, dy = self._x - cx, self._y - cy
        if shape["kind"] == "cylinders":
            return dx * dx + dy * dy <= float(shape["radius"]) ** 2
        c, s = math.cos(yaw), math.sin(yaw)
        lx, ly = shape["size"][:2]
        return (np.abs(c * dx + s * dy) <= lx / 2) & (np.abs(-s * dx + c * dy) <= ly / 2)

    def _disc(self, x: float, y: float, r: float) -> np.ndarray:
        r = max(r, self.m_per_px)  # at least a pixel wide
        return (self._x - x) ** 2 + (self._y - y) ** 2 <= r * r

    def _line(self, img: np.ndarray, a: tuple, b: tuple, color) -> None:
        n = max(2, int(math.hypot(b[0] - a[0], b[1] - a[1]) / self.m_per_px) * 2)
        for t in np.linspace(0.0, 1.0, n):
            col = int((a[0] + t * (b[0] - a[0]) - self.x0) / self.m_per_px)
            row = int((self.y1 - (a[1] + t * (b[1] - a[1]))) / self.m_per_px)
            if 0 <= row < self.size and 0 <= col < self.size:
                img[row, col] = color

    def frame(self, sim, goal: tuple[float, float] | None = None, goal_range: float = 0.2,
              points: np.ndarray | None = None) -> np.ndarray:
        """The scene now: `sim` a tb3_sim_bullet Simulator of this world; `goal` (x, y) or None; `points` (N, 2)
        exploration points still to reach, drawn as small dots."""
        img = self._background.copy()
        poses: dict[str, tuple] = {}
        for model, local, shape in self._moving:
            if model not in poses:
                poses[model] = sim.get_model_state(model)[0]
            p = pose_compose(poses[model], local)
            img[self._mask(shape, p[0], p[1], yaw_from_quat(p[3:7]))] = MOVING
        if goal is not None:
            img[self._disc(goal[0], goal[1], goal_range)] = GOAL
        for px, py in (points if points is not None else ()):
            img[self._disc(float(px), float(py), 0.03)] = POINT
        x, y, yaw = sim.robot_pose()
        img[self._disc(x, y, self.robot_radius)] = ROBOT
        self._line(img, (x, y), (x + self.robot_radius * math.cos(yaw), y + self.robot_radius * math.sin(yaw)),
                   HEADING)
        return img
