"""The stage table: every number in which the four reference stages differ, in one place.

The reference kept four near-identical `environment_stage_N.py` files; here the differences are data
(reference sections 2.2, 4.1, 4.4, 4.6, 5). Everything else (state maths, reward, goal sampling) reads this table.
"""
from __future__ import annotations

from dataclasses import dataclass

# Action set (reference 4.4): 5 actions, fixed forward speed, omega = (2 - action) * 1.5 * 0.5.
ACTION_SIZE = 5
LINEAR_SPEED = 0.15  # m/s
MAX_ANGULAR_SPEED = 1.5  # rad/s

SCAN_BEAMS = 24
SCAN_MAX = 3.5  # the reference maps +inf to this fixed number
COLLISION_RANGE = 0.13  # collision when 0 < min(scan) < 0.13
GOAL_RANGE = 0.2  # goal when the (2-dp rounded) distance < 0.2
PROXIMITY_RANGE = 0.5  # stage 4: penalty when obstacle_min_range < 0.5
MAX_STEP_INDEX = 500  # timeout after step index t = 500 (t >= 500), stage 2: t > 500
FIRST_GOAL = (0.6, 0.0)


def action_to_twist(action: int) -> tuple[float, float]:
    """(linear, angular) for an action; action 0 = +1.5 rad/s, the hardest left (CCW) turn (reference quirk 1)."""
    if not 0 <= int(action) < ACTION_SIZE:
        raise ValueError(f"action {action} out of range 0..{ACTION_SIZE - 1}")
    return LINEAR_SPEED, ((ACTION_SIZE - 1) / 2 - int(action)) * MAX_ANGULAR_SPEED * 0.5


@dataclass(frozen=True)
class Stage:
    number: int
    world: str  # tb3_sim_bullet world name
    state_size: int  # 24 beams + heading + distance (+ obstacle_min_range + obstacle_angle)
    obstacle_features: bool
    collision_reward: float
    goal_reward: float
    proximity_penalty: float  # added to the shaped reward when obstacle_min_range < PROXIMITY_RANGE
    timeout_strict: bool  # True: done when t > 500 (stage 2); False: t >= 500
    respawn: str  # "grid" (stages 1-3) or "list" (stage 4)
    spawn_pose: tuple[float, float, float]  # robot (x, y, yaw) after reset_simulation

    def is_timeout(self, t: int) -> bool:
        """The node's timeout test after the step with index t (0-based)."""
        return t > MAX_STEP_INDEX if self.timeout_strict else t >= MAX_STEP_INDEX

    @property
    def max_steps(self) -> int:
        """Number of steps of an episode that neither collides: 501 (502 in stage 2)."""
        return MAX_STEP_INDEX + (2 if self.timeout_strict else 1)


STAGES = {
    1: Stage(1, "stage_1", 26, False, -200.0, 200.0, 0.0, False, "grid", (0.0, 0.0, 0.0)),
    2: Stage(2, "stage_2", 28, True, -150.0, 200.0, 0.0, True, "grid", (0.0, 0.0, 0.0)),
    3: Stage(3, "stage_3", 28, True, -150.0, 200.0, 0.0, False, "grid", (0.0, 0.0, 0.0)),
    4: Stage(4, "stage_4", 28, True, -500.0, 1000.0, -5.0, False, "list", (-0.7, 0.0, 0.0)),
}


def get_stage(number) -> Stage:
    try:
        return STAGES[int(number)]
    except (KeyError, ValueError, TypeError):
        raise ValueError(f"unknown stage {number!r}; stages are {sorted(STAGES)}") from None
