"""The reference `Env` (environment_stage_N.py) over a backend, without rospy.

Backend interface (docs/design.md); both `inprocess.InProcessBackend` and `environment.RosBackend` implement it:
    reset_simulation()                  reset time, models and command
    send_cmd(v, w)                      command the robot (held until the next command)
    wait_observation() -> (ranges, (x, y, yaw), stamp)
                                        the first scan after the last command / reset, the pose matched to it,
                                        and its sim time stamp
    spawn_goal(x, y), delete_goal()     the goal marker (model `goal`); delete_goal tolerates a missing goal

Call sequence (the same on every backend, which is what makes the ROS and in-process paths give identical numbers):
    reset():  reset_simulation, wait_observation, [first call: delete a stale goal, spawn the first goal], d0, state
    step(a):  send_cmd(0.15, w(a)), wait_observation, getState, setReward
              on collision or goal: send_cmd(0, 0), wait_observation (the robot stops; one scan period in lockstep)
              on goal: delete_goal, spawn_goal(next sample), d0 from the stopped pose; the episode continues
"""
from __future__ import annotations

import numpy as np

from . import state_reward as sr
from .goals import make_sampler
from .stages import action_to_twist, get_stage


class Shutdown(Exception):
    """Raised by a backend when its process is shutting down (ROS shutdown); train_loop saves and stops."""


class GoalRespawn:
    """respawnGoal.Respawn's logic over a backend: getPosition(position_check, delete) -> (x, y)."""

    def __init__(self, backend, sampler):
        self.backend = backend
        self.sampler = sampler
        self.goal_position = None
        self.spawned = False

    def getPosition(self, position_check=False, delete=False):  # noqa: N802 - reference name
        if delete or not self.spawned:
            self.backend.delete_goal()  # on the first call this removes a goal left by an earlier run
        goal = self.sampler.next() if position_check else self.sampler.initial()
        self.place(*goal)
        return goal

    def place(self, x: float, y: float) -> None:
        """Spawn the goal marker at (x, y) (the caller deleted the old one)."""
        self.backend.spawn_goal(float(x), float(y))
        self.spawned = True
        self.goal_position = (float(x), float(y))


class Env:
    """Reference method names: reset, step, getState, setReward, getOdometry, getGoalDistace, getGoal, getPosition.

    After each step: `last_event` is "goal", "collision" or None, `stamp` the sim time of the observation,
    `goals_reached` counts goals since reset()."""

    def __init__(self, stage, backend, seed: int = 0, sampler=None, respawn=None, respawn_on_goal: bool = True,
                 range_min: float = sr.DEFAULT_RANGE_MIN, reference_scan: bool = False):
        self.stage = get_stage(stage)
        self.backend = backend
        self.respawn_goal = respawn or GoalRespawn(backend, sampler or make_sampler(self.stage, seed))
        self.respawn_on_goal = respawn_on_goal
        self.range_min = range_min
        self.reference_scan = reference_scan
        self.goal_x, self.goal_y = 0.0, 0.0
        self.position = (0.0, 0.0)
        self.yaw = 0.0
        self.heading = 0.0
        self.goal_distance = 0.0  # d0
        self.initGoal = True
        self.get_goalbox = False
        self.last_event = None
        self.goals_reached = 0
        self.stamp = 0.0
        self.state_size = self.stage.state_size
        self.action_size = 5

    # ---- reference helpers
    def getGoalDistace(self) -> float:  # noqa: N802 - the reference's spelling
        return sr.goal_distance(self.position[0], self.position[1], self.goal_x, self.goal_y)

    getGoalDistance = getGoalDistace

    def getOdometry(self, pose) -> None:  # noqa: N802
        """Position, yaw and heading from a pose (x, y, yaw); the reference did this in its /odom callback."""
        x, y, yaw = pose
        self.position = (float(x), float(y))
        self.yaw = float(yaw)
        self.heading = sr.heading_to_goal(x, y, yaw, self.goal_x, self.goal_y)

    def getGoal(self):  # noqa: N802
        return self.goal_x, self.goal_y

    def getPosition(self):  # noqa: N802
        return self.position

    def getState(self, scan):  # noqa: N802
        """(state vector, collision) from raw beams; sets the goal flag when the rounded distance < 0.2."""
        ranges = sr.preprocess_scan(scan, self.range_min, reference=self.reference_scan)
        done = sr.is_collision(ranges)
        distance = self.getGoalDistace()
        if sr.is_goal(distance):
            self.get_goalbox = True
        return sr.build_state(ranges, self.heading, distance, self.stage), done

    def setReward(self, state, done, action) -> float:  # noqa: N802
        reward = sr.shaped_reward(state, action, self.goal_distance, self.stage)
        self.last_event = None
        if done:
            reward = self.stage.collision_reward
            self.last_event = "collision"
        if self.get_goalbox:  # checked after the collision, so it overrides it (reference quirk 7)
            reward = self.stage.goal_reward
            self.last_event = "goal"
            self.goals_reached += 1
        if self.last_event:
            self._stop()
        if self.get_goalbox:
            if self.respawn_on_goal:
                self.goal_x, self.goal_y = self.respawn_goal.getPosition(True, delete=True)
            self.goal_distance = self.getGoalDistace()
            self.get_goalbox = False
        return reward

    # ---- episode API
    def _observe(self):
        scan, pose, stamp = self.backend.wait_observation()
        self.stamp = float(stamp)
        self.getOdometry(pose)
        return scan

    def _stop(self) -> None:
        """Zero twist, and the observation it produces (keeps lockstep in step; the pose d0 is measured from)."""
        self.backend.send_cmd(0.0, 0.0)
        self._observe()

    def step(self, action):
        v, w = action_to_twist(action)
        self.backend.send_cmd(v, w)
        scan = self._observe()
        state, done = self.getState(scan)
        reward = self.setReward(state, done, action)
        return state, reward, done

    def reset(self):
        self.backend.reset_simulation()
        scan = self._observe()
        if self.initGoal:
            self.goal_x, self.goal_y = self.respawn_goal.getPosition()
            self.initGoal = False
            self.getOdometry((self.position[0], self.position[1], self.yaw))  # heading to the new goal
        self.goal_distance = self.getGoalDistace()
        self.goals_reached = 0
        self.last_event = None
        state, _ = self.getState(scan)
        return state

    def set_goal(self, x: float, y: float) -> None:
        """Replace the goal (for callers that choose goals themselves, e.g. inference over goals.txt).

        Deletes the old marker, spawns the new one, recomputes heading and d0 from the last pose."""
        self.respawn_goal.backend.delete_goal()
        self.respawn_goal.place(x, y)
        self.goal_x, self.goal_y = float(x), float(y)
        self.initGoal = False
        self.get_goalbox = False
        self.getOdometry((self.position[0], self.position[1], self.yaw))
        self.goal_distance = self.getGoalDistace()
