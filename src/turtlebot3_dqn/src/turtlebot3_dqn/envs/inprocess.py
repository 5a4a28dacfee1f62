"""A backend for `env_core.Env` that drives `tb3_sim_bullet.simulator.Simulator` directly: no ROS, no sockets.

It does what the `gazebo` node does in lockstep mode (docs/design.md), in the same order, so that for the same
world, seed and action sequence it produces the same scans and poses as the ROS path:
  send_cmd(v, w)      set_cmd, advance one scan period (6 ticks of 1/30 s), then take the scan
  reset_simulation()  Simulator.reset() (reseeds the noise), then take a scan at once
  wait_observation()  that scan, the pose at that tick, and the sim time
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from tb3_sim_bullet import simulator as simmod
from tb3_sim_bullet.paths import goal_box_sdf as goal_box_sdf_path
from tb3_sim_bullet.transforms import quat_from_yaw
from tb3_sim_bullet.world import load_world
from turtlebot3_dqn.envs.engine import Env
from turtlebot3_dqn.tasks.preset import Task
from turtlebot3_dqn.tasks.state import yaw_from_quaternion

GOAL_NAME = "goal"


def goal_box_sdf() -> str:
    return Path(goal_box_sdf_path()).read_text()


class InProcessBackend:
    def __init__(self, world="stage_1", seed: int = 0, lidar_beams: int = 24, scripted_motion: bool = True,
                 simulator=None, noise_seeding: str = "fixed", robot: str | None = None):
        self.sim = simulator or simmod.Simulator(load_world(world), seed=seed, lidar_beams=lidar_beams,
                                                 scripted_motion=scripted_motion, noise_seeding=noise_seeding,
                                                 robot=robot)
        self.scan_period_ticks = simmod.LOCKSTEP_TICKS  # what the gazebo node advances per command
        self.goal_xml = goal_box_sdf()
        self._observation: tuple[np.ndarray, tuple[float, float, float], float] | None = None  # (scan, pose, time)
        # as the LaserScan message carries it (float32), so -inf/NaN beams map to the same number on both paths
        self.range_min = float(np.float32(self.sim.lidar.range_min))

    def _take_observation(self) -> None:
        # the pose goes through the quaternion the node publishes on /odom, so both paths see the same yaw bits
        x, y, yaw = self.sim.robot_pose()
        yaw = yaw_from_quaternion(*quat_from_yaw(yaw))
        self._observation = (self.sim.scan(), (x, y, yaw), float(self.sim.time))

    def reset_simulation(self) -> None:
        self.sim.reset()
        self._take_observation()

    def send_cmd(self, v: float, w: float) -> None:
        self.sim.set_cmd(v, w)
        self.sim.advance(self.scan_period_ticks)
        self._take_observation()

    def wait_observation(self):
        if self._observation is None:
            self._take_observation()
        obs, self._observation = self._observation, None
        return obs

    def spawn_goal(self, x: float, y: float) -> None:
        self.sim.spawn_sdf(GOAL_NAME, self.goal_xml, (x, y, 0.0, 0.0, 0.0, 0.0, 1.0))

    def delete_goal(self) -> None:
        if self.sim.has_model(GOAL_NAME):
            self.sim.delete_model(GOAL_NAME)

    def training_state(self) -> dict:
        """engine.Env.training_state's backend part: the simulator's reset count (the goal marker is the Env's)."""
        return {"resets": int(self.sim.resets)}

    def restore_training_state(self, state: dict) -> None:
        self.sim.resets = int(state["resets"])

    def world_layout(self):
        world = self.sim.world
        return world.geometry(), (world.robot.x, world.robot.y)

    def close(self) -> None:
        close = getattr(self.sim, "close", None)
        if close:
            close()


def make_env(task: Task, seed: int = 0, noise_seeding: str = "fixed", world=None, **env_kw) -> Env:
    """An `engine.Env` of a task over a fresh in-process simulator: the task's world (or `world`: a name, variant
    or .yaml path) with the task's robot and lidar beams, seeded."""
    backend = InProcessBackend(world or task.world, seed=seed, lidar_beams=task.lidar.beams,
                               noise_seeding=noise_seeding, robot=task.robot)
    return Env(task, backend, seed=seed, range_min=backend.range_min, **env_kw)
