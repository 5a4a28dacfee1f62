"""Scripted obstacle motions: the data read from world files and the small state machines that run them.

Both stand in for the reference's mover nodes (moving_obstacle, combination_obstacle_1/2), but run on sim time, so a
lockstep run moves the obstacles identically every time.
"""
import math
from dataclasses import dataclass

from .clock import TICK, seconds_to_ticks
from .transforms import normalize_quat, quat_from_yaw, quat_mul


@dataclass(frozen=True)
class Rotate:
    """Rigid rotation of the whole model about the vertical axis through `center` at `rate` rad/s (CCW positive)."""
    center: tuple
    rate: float

    def runner(self):
        return RotateRunner(self)


@dataclass(frozen=True)
class Waypoints:
    """The reference waypoint loop: every `period` s of sim time add (dx, dy) of the current state to the model's
    position; after the move, if within `tolerance` (per axis) of the state's target, go to the next state; before the
    move, if within `tolerance` of `start`, force state 0 (this re-synchronises the loop after a reset)."""
    period: float
    tolerance: float
    start: tuple
    steps: tuple  # ((dx, dy, target_x, target_y), ...)

    def runner(self):
        return WaypointRunner(self)


@dataclass(frozen=True)
class Kicks:
    """The reference `moving_obstacle` node as Gazebo runs it: every `period` s of sim time (from t = 0, also right
    after a reset) the model's spin is set to `rate` rad/s about its centre of mass (the model origin), and ground
    friction brakes it in between (friction.py). Deterministic: the kicks are at t = n * period exactly."""
    rate: float
    period: float

    def runner(self):
        return KickRunner(self)


class KickRunner:
    """Emits the kick times; the simulator applies each kick as a set twist and integrates the braking."""
    kicks = True

    def __init__(self, spec):
        self.spec = spec
        self.twist_at_kick = (0.0, 0.0, 0.0, 0.0, 0.0, spec.rate)
        self._n = 1  # index of the next kick (the kick at t = 0 is the reset's)

    def reset(self):
        self._n = 1

    def kick_times(self, t0, t1):
        """Kick times n * period in (t0, t1] (seconds of sim time); called once per tick, in tick order."""
        T = self.spec.period
        n = self._n
        if n * T > t1 + 1e-12 and (n - 1) * T <= t0 + 1e-12:
            return ()  # the common case: no kick in this tick
        if n * T <= t0 + 1e-12 or (n - 1) * T > t0 + 1e-12:  # time jumped (reset_world keeps the clock running)
            n = math.floor(t0 / T + 1e-9) + 1
        out = []
        while n * T <= t1 + 1e-12:
            out.append(n * T)
            n += 1
        self._n = n
        return out

    def twist(self, pose):
        return (0.0,) * 6  # the model's own (braked) twist is the whole of it


class RotateRunner:
    kicks = False

    def __init__(self, spec):
        self.cx, self.cy = spec.center
        self.rate = spec.rate
        d = spec.rate * TICK
        self._dtheta = abs(d)
        self._c, self._s = math.cos(d), math.sin(d)
        self._q = quat_from_yaw(d)

    def reset(self):
        pass

    def step(self, ticks, pose, reach):
        """New pose after one tick and a bound on how far any point of the model moved."""
        rx, ry = pose[0] - self.cx, pose[1] - self.cy
        nx = self.cx + self._c * rx - self._s * ry
        ny = self.cy + self._s * rx + self._c * ry
        q = normalize_quat(quat_mul(self._q, pose[3:7]))
        return (nx, ny, pose[2]) + q, (math.hypot(rx, ry) + reach) * self._dtheta

    def twist(self, pose):
        return (-self.rate * (pose[1] - self.cy), self.rate * (pose[0] - self.cx), 0.0, 0.0, 0.0, self.rate)


def waypoint_step(spec: Waypoints, state: int, x: float, y: float):
    """One move of the reference waypoint loop (combination_obstacle_1 / _2): (x, y, state, (dx, dy)) after it.
    Used by the simulator's scripted motion and by the ROS mover nodes."""
    tol = spec.tolerance
    sx, sy = spec.start
    if abs(x - sx) < tol and abs(y - sy) < tol:
        state = 0
    dx, dy, tx, ty = spec.steps[state]
    x += dx
    y += dy
    if abs(x - tx) < tol and abs(y - ty) < tol:
        state = (state + 1) % len(spec.steps)
    return x, y, state, (dx, dy)


class WaypointRunner:
    kicks = False

    def __init__(self, spec):
        self.spec = spec
        self.period_ticks = seconds_to_ticks(spec.period, "waypoint period")
        self.state = 0

    def reset(self):
        self.state = 0

    def step(self, ticks, pose, reach):
        if ticks % self.period_ticks:
            return None, 0.0
        x, y, self.state, (dx, dy) = waypoint_step(self.spec, self.state, pose[0], pose[1])
        return (x, y) + tuple(pose[2:]), math.hypot(dx, dy)

    def twist(self, pose):
        return (0.0,) * 6  # a teleport, as the reference movers publish it (zero twist)
