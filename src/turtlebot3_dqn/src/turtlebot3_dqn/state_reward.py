"""State, reward and terminal tests of the reference environments (reference sections 4.2-4.5), as pure functions.

Used by `env_core.Env` (and so by the ROS and the in-process paths alike) and by the tests. No rospy.

Deliberate fix (README, deviations): a -inf beam (REP 117: "closer than range_min") and a NaN beam are read as
`range_min`, i.e. as a collision-range reading. The reference let -inf through (min() = -inf, which disables the
`0 < min < 0.13` collision test) and mapped NaN to 0 (which also never triggers it). `reference=True` gives the
reference mapping for comparison.
"""
from __future__ import annotations

import math

import numpy as np

from .stages import COLLISION_RANGE, GOAL_RANGE, PROXIMITY_RANGE, SCAN_MAX, Stage

DEFAULT_RANGE_MIN = 0.12


def preprocess_scan(ranges, range_min: float = DEFAULT_RANGE_MIN, reference: bool = False) -> np.ndarray:
    """Beams as float64: +inf -> 3.5; -inf and NaN -> range_min (reference=True: NaN -> 0, -inf kept)."""
    scan = np.array(ranges, dtype=np.float64)  # float32 -> float64 is exact, like rospy's float32[] -> float
    scan[scan == np.inf] = SCAN_MAX
    if reference:
        scan[np.isnan(scan)] = 0.0
    else:
        scan[np.isnan(scan) | (scan == -np.inf)] = range_min
    return scan


def yaw_from_quaternion(qx: float, qy: float, qz: float, qw: float) -> float:
    """Yaw (rotation about z) of a quaternion, as tf's euler_from_quaternion gives it."""
    return math.atan2(2.0 * (qw * qz + qx * qy), 1.0 - 2.0 * (qy * qy + qz * qz))


def heading_to_goal(x: float, y: float, yaw: float, goal_x: float, goal_y: float) -> float:
    """Goal bearing minus yaw, wrapped once into [-pi, pi], rounded to 2 dp (positive: goal to the left)."""
    heading = math.atan2(goal_y - y, goal_x - x) - yaw
    if heading > math.pi:
        heading -= 2 * math.pi
    elif heading < -math.pi:
        heading += 2 * math.pi
    return round(heading, 2)


def goal_distance(x: float, y: float, goal_x: float, goal_y: float) -> float:
    """Euclidean distance to the goal rounded to 2 dp (so "< 0.2" means a true distance < 0.195)."""
    return round(math.hypot(goal_x - x, goal_y - y), 2)


def is_collision(scan: np.ndarray) -> bool:
    """The reference test 0 < min(scan) < 0.13 on the preprocessed scan."""
    m = float(np.min(scan))
    return 0.0 < m < COLLISION_RANGE


def is_goal(distance: float) -> bool:
    return distance < GOAL_RANGE


def build_state(scan: np.ndarray, heading: float, distance: float, stage: Stage) -> np.ndarray:
    """The state vector: beams, heading, distance (+ obstacle_min_range, obstacle_angle for stages 2-4).

    obstacle_min_range = min(scan) rounded to 2 dp; obstacle_angle is the *index* of that minimum (reference 4.2)."""
    extra = [heading, distance]
    if stage.obstacle_features:
        extra += [round(float(np.min(scan)), 2), float(np.argmin(scan))]
    state = np.concatenate([scan, np.array(extra, dtype=np.float64)])
    if state.shape[0] != stage.state_size:
        raise ValueError(f"stage {stage.number} expects {stage.state_size - len(extra)} beams, got {scan.shape[0]}")
    return state


def state_heading_distance(state: np.ndarray, stage: Stage) -> tuple[float, float]:
    """(heading, distance) read back from a state vector, as the reference's setReward does."""
    if stage.obstacle_features:
        return float(state[-4]), float(state[-3])
    return float(state[-2]), float(state[-1])


def yaw_reward(heading: float, action: int, action_size: int = 5) -> float:
    """Triangle wave of the heading error to the action's target angle theta = (2 - action) * pi / 8.

    +1 at heading = theta, 0 at +-pi/2 from it, -1 at +-pi. Equal (to 1e-15) to the reference's modf/modulo form."""
    theta = ((action_size - 1) / 2 - action) * math.pi / 8
    error = math.remainder(heading - theta, 2 * math.pi)  # in [-pi, pi]
    return 1.0 - 2.0 * abs(error) / math.pi


def distance_rate(distance: float, d0: float) -> float:
    """2 ** (d / d0): about 2 far from the goal, 1 at it (reference quirk 3). d0 is floored at 0.01 (see README)."""
    return 2.0 ** (distance / max(d0, 0.01))


def shaped_reward(state: np.ndarray, action: int, d0: float, stage: Stage) -> float:
    """round(5 * yaw_reward, 2) * distance_rate, plus stage 4's -5 when obstacle_min_range < 0.5."""
    heading, distance = state_heading_distance(state, stage)
    reward = round(yaw_reward(heading, action) * 5, 2) * distance_rate(distance, d0)
    if stage.proximity_penalty and float(state[-2]) < PROXIMITY_RANGE:
        reward += stage.proximity_penalty
    return reward


def reference_yaw_reward(heading: float, action: int) -> float:
    """The reference's own expression (for the tests that check `yaw_reward` against it)."""
    angle = -math.pi / 4 + heading + (math.pi / 8 * action) + math.pi / 2
    return 1 - 4 * math.fabs(0.5 - math.modf(0.25 + 0.5 * angle % (2 * math.pi) / math.pi)[0])
