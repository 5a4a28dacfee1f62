"""Obstacle motion of the reference mover nodes (reference 1.3, 1.4), as pure state machines; no rospy.

`moving_obstacle` (stage 3) sends the group `obstacle` its pose with angular.z = 0.5 rad/s about every 0.115 s (the
reference's loop: wait for a model_states message, publish, sleep 0.1 s); friction stops the group in between.
`combination_obstacle_1` / `_2` (stage 4) move `obstacle_1` / `obstacle_2` by (dx, dy) per tick towards a target,
switching to the next state once within 0.05 m (per axis) of it, and back to state 0 whenever the model is within
0.05 m of its start point (which re-synchronises the machine after a reset). One tick = 0.1 s.
"""
from __future__ import annotations

TICK_SECONDS = 0.1
ROTATION_RATE = 0.5  # rad/s, stage 3
KICK_PERIOD = 0.115  # s between the reference moving_obstacle's messages (0.1 s sleep + waiting for model_states)
TOLERANCE = 0.05

# (dx, dy, target_x, target_y) per state
OBSTACLE_1 = (
    (-0.005, -0.012, 1.5, 0.8), (-0.010, 0.007, 0.5, 1.5), (-0.008, -0.002, -0.3, 1.3), (-0.007, -0.005, -1.0, 0.8),
    (-0.010, 0.007, -2.0, 1.5), (-0.002, -0.007, -2.2, 0.8), (0.004, -0.011, -1.8, -0.3), (0.003, -0.007, -1.5, -1.0),
    (0.009, 0.007, -0.6, -0.3), (0.011, -0.011, 0.5, -1.4), (0.006, -0.006, 1.1, -2.0), (0.009, 0.010, 2.0, -1.0),
    (-0.008, 0.010, 1.2, 0.0), (-0.007, 0.005, 0.5, 0.5), (0.017, 0.008, 2.2, 1.3), (-0.002, 0.007, 2.0, 2.0),
)
OBSTACLE_2 = (
    (0.007, -0.001, -1.3, -2.1), (0.009, 0.009, -0.4, -1.2), (-0.006, 0.006, -1.0, -0.6), (0.008, -0.001, -0.2, -0.7),
    (0.013, -0.013, 1.1, -2.0), (0.009, 0.010, 2.0, -1.0), (-0.008, 0.010, 1.2, 0.0), (-0.007, 0.020, 0.5, 2.0),
    (-0.013, -0.001, -2.1, 1.8), (0.008, -0.008, -0.5, 0.2), (-0.002, -0.0115, -0.9, -2.1), (-0.011, 0.001, -2.0, -2.0),
)
MOVERS = {"obstacle_1": (OBSTACLE_1, (2.0, 2.0)), "obstacle_2": (OBSTACLE_2, (-2.0, -2.0))}


class WaypointMover:
    def __init__(self, table, start):
        self.table = tuple(table)
        self.start = tuple(start)
        self.state = 0

    def step(self, x: float, y: float) -> tuple[float, float]:
        """The next (x, y) of the model from its current (x, y)."""
        if abs(x - self.start[0]) < TOLERANCE and abs(y - self.start[1]) < TOLERANCE:
            self.state = 0
        dx, dy, tx, ty = self.table[self.state]
        x, y = x + dx, y + dy
        if abs(x - tx) < TOLERANCE and abs(y - ty) < TOLERANCE:
            self.state = (self.state + 1) % len(self.table)
        return x, y


def mover_for(model_name: str) -> WaypointMover:
    table, start = MOVERS[model_name]
    return WaypointMover(table, start)
