"""Obstacle motion of the reference mover nodes (reference 1.3, 1.4), read from the world files; no rospy.

`moving_obstacle` (stage 3) sends the group `obstacle` its pose with angular.z = the world's kick rate (0.5 rad/s)
every kick period (0.115 s: the reference's loop of waiting for a model_states message, publishing, sleeping 0.1 s);
friction stops the group in between. `combination_obstacle_1` / `_2` (stage 4) run the waypoint loop of
`obstacle_1` / `obstacle_2` that the stage-4 world file holds (tb3_sim_bullet.motions.waypoint_step, the same code
the simulator's scripted motion runs), one move per period (0.1 s).
"""
from __future__ import annotations

from tb3_sim_bullet.motions import Kicks, Waypoints, waypoint_step
from tb3_sim_bullet.world import load_world


def world_motion(world: str, model: str, kind):
    """The scripted motion of `model` in `world` (a world name or path), which must be of type `kind`."""
    w = load_world(world)
    try:
        motion = w.model(model).motion
    except KeyError:
        raise ValueError(f"world {w.name} ({w.path}) has no model {model!r}") from None
    if not isinstance(motion, kind):
        raise ValueError(f"{w.path}: model {model!r} has no {kind.__name__.lower()} motion")
    return motion


def kicks(world: str = "stage_3", model: str = "obstacle") -> Kicks:
    return world_motion(world, model, Kicks)


class WaypointMover:
    def __init__(self, spec: Waypoints):
        self.spec = spec
        self.start = tuple(spec.start)
        self.state = 0

    @property
    def period(self) -> float:
        return self.spec.period

    def step(self, x: float, y: float) -> tuple[float, float]:
        """The next (x, y) of the model from its current (x, y)."""
        x, y, self.state, _ = waypoint_step(self.spec, self.state, x, y)
        return x, y


def mover_for(model_name: str, world: str = "stage_4") -> WaypointMover:
    return WaypointMover(world_motion(world, model_name, Waypoints))
