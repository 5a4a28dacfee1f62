"""Robot models (collision geometry in the base_footprint frame, lidar mount) and the diff-drive kinematics.

Burger numbers: turtlebot3_burger.urdf.xacro (base_link is 0.010 above base_footprint). The caster is left out: it
lies under the body box in plan view and below every obstacle's reach.
"""
import math
from dataclasses import dataclass

from .shapes import Shape
from .transforms import quat_from_rpy


@dataclass(frozen=True)
class RobotModel:
    name: str
    shapes: tuple       # collision shapes in base_footprint
    scan_offset: tuple  # base_scan origin in base_footprint (x, y, z)
    wheel_separation: float
    wheel_radius: float

    def reach(self):
        """Largest horizontal distance of any collision point from the base_footprint origin (planar motion bound)."""
        r = 0.0
        for s in self.shapes:
            if s.kind == "box":
                # an upright box: its horizontal corners
                hx, hy = 0.5 * s.size[0], 0.5 * s.size[1]
                r = max(r, max(math.hypot(s.pos[0] + sx * hx, s.pos[1] + sy * hy) for sx in (-1, 1) for sy in (-1, 1)))
            else:
                r = max(r, math.hypot(s.pos[0], s.pos[1]) + s.half_diagonal())
        return r


_WHEEL_Q = quat_from_rpy(-math.pi / 2, 0.0, 0.0)  # cylinder axis along y

BURGER = RobotModel(
    name="burger",
    shapes=(
        Shape("box", "base_link", pos=(-0.032, 0.0, 0.080), size=(0.140, 0.140, 0.143), color=(0.3, 0.3, 0.3, 1)),
        # base_scan collision: r 0.055, length 0.0315, at (0.015, 0, -0.0065) from base_scan (-0.032, 0, 0.182)
        Shape("cylinder", "base_scan", pos=(-0.017, 0.0, 0.1755), radius=0.055, length=0.0315, color=(0.1, 0.1, 0.1, 1)),
        Shape("cylinder", "wheel_left_link", pos=(0.0, 0.080, 0.033), quat=_WHEEL_Q, radius=0.033, length=0.018,
              color=(0.1, 0.1, 0.1, 1)),
        Shape("cylinder", "wheel_right_link", pos=(0.0, -0.080, 0.033), quat=_WHEEL_Q, radius=0.033, length=0.018,
              color=(0.1, 0.1, 0.1, 1)),
    ),
    scan_offset=(-0.032, 0.0, 0.182),
    wheel_separation=0.160,
    wheel_radius=0.033,
)

ROBOT_MODELS = {"burger": BURGER}


def integrate(x, y, yaw, v, w, dt):
    """Exact unicycle motion over dt at constant (v, w): a straight line or a circular arc."""
    th = w * dt
    if abs(th) < 1e-9:
        c, s = math.cos(yaw + 0.5 * th), math.sin(yaw + 0.5 * th)
        return x + v * dt * c, y + v * dt * s, yaw + th
    r = v / w
    y2 = yaw + th
    return x + r * (math.sin(y2) - math.sin(yaw)), y - r * (math.cos(y2) - math.cos(yaw)), y2


def wrap_angle(a):
    return math.atan2(math.sin(a), math.cos(a))
