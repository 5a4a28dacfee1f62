"""Seed 000's inference step: drive a trained policy to each goal of a list and write a run folder; no rospy.

The loop is backend-agnostic (the ROS backend of `environment`, or the in-process one of `inprocess`), so the
same code writes the run folder whether the simulator is behind ROS or in this process.

Per goal: put the marker there, drive greedily until the goal is reached (distance < 0.2 m), a collision or
`max_steps` steps; after a goal the robot goes on from where it stands, after a collision or a timeout (or
always, with `reset_each_episode`) the simulation is reset.
"""
from __future__ import annotations

import contextlib
import math
import time
from dataclasses import dataclass
from typing import Callable, Sequence

from . import state_reward as sr
from .run_folder import EpisodeResult, RunFolder, RunFolderError
from .stages import action_to_twist, get_stage


class StageObserver:
    """The training Env's maths for a goal chosen by the caller: observation -> (state, collided, reached)."""

    def __init__(self, stage, range_min: float = sr.DEFAULT_RANGE_MIN):
        self.stage = get_stage(stage)
        self.range_min = range_min
        self.goal = (0.0, 0.0)

    def set_goal(self, x: float, y: float) -> None:
        self.goal = (x, y)

    def observe(self, ranges, pose):
        x, y, yaw = pose
        scan = sr.preprocess_scan(ranges, self.range_min)
        heading = sr.heading_to_goal(x, y, yaw, *self.goal)
        distance = sr.goal_distance(x, y, *self.goal)
        return sr.build_state(scan, heading, distance, self.stage), sr.is_collision(scan), sr.is_goal(distance)

    @staticmethod
    def command(action: int):
        return action_to_twist(action)


@dataclass
class Summary:
    episodes: int
    goals: int
    collisions: int
    timeouts: int
    mean_travel_time: float  # over successful episodes, sim seconds
    wall_seconds: float

    def line(self) -> str:
        rate = 100.0 * self.goals / self.episodes if self.episodes else 0.0
        return (f"{self.episodes} episodes: success {rate:.1f} % ({self.goals}), collisions {self.collisions}, "
                f"timeouts {self.timeouts}, mean travel time of successes {self.mean_travel_time:.2f} s (sim time); "
                f"the whole run took {self.wall_seconds:.1f} s of wall time")


def summarize(results: Sequence[EpisodeResult], wall_seconds: float = 0.0) -> Summary:
    ok = [r.travel_time for r in results if r.succeeded]
    return Summary(len(results), len(ok), sum(r.outcome == "collision" for r in results),
                   sum(r.outcome == "timeout" for r in results), sum(ok) / len(ok) if ok else float("nan"),
                   wall_seconds)


def tracked_positions(tracked, model_pose: Callable[[str], tuple]) -> list[tuple[float, float]]:
    """World (x, y) of each tracked obstacle point: `tracked` is World.tracked_obstacles(), `model_pose(name)`
    returns (x, y, yaw) of a model. Poses of one model are fetched once per call."""
    poses: dict[str, tuple] = {}
    out = []
    for _label, model, (dx, dy) in tracked:
        if model not in poses:
            poses[model] = model_pose(model)
        x, y, yaw = poses[model]
        c, s = math.cos(yaw), math.sin(yaw)
        out.append((x + c * dx - s * dy, y + s * dx + c * dy))
    return out


class GoalRunner:
    """Drives `policy(state) -> action` over `goals` through `backend`, writing into `folder`.

    `stage_env` (a StageObserver) turns an observation into (state, collided, reached) for the current goal and
    gives the command of an action; `obstacles(robot_pose, t)` returns the tracked obstacle points (x, y) now. `on_goal(ep, x, y, t)` and
    `on_result(EpisodeResult)` let the ROS node publish each goal and result."""

    def __init__(self, backend, stage_env, policy, obstacles, folder: RunFolder, max_steps: int = 500,
                 reset_each_episode: bool = False, log: Callable[[str], None] = print,
                 on_goal=None, on_result=None, stop_requested: Callable[[], bool] = lambda: False,
                 deferred=contextlib.nullcontext):
        self.backend, self.env, self.policy, self.obstacles = backend, stage_env, policy, obstacles
        self.folder, self.max_steps, self.reset_each_episode = folder, max_steps, reset_each_episode
        self.log, self.on_goal, self.on_result, self.stop_requested = log, on_goal, on_result, stop_requested
        self.deferred = deferred  # a signal must not tear an episode's files: see guard.Interrupts

    def run(self, goals: Sequence[tuple[float, float]]) -> Summary:
        t_wall = time.monotonic()
        start = len(self.folder.done)
        obs = self._reset()
        if start:
            obs = self._replay(goals[:start], obs)
        for ep in range(start, len(goals)):
            if self.stop_requested():
                break
            result, obs = self._episode(ep, goals[ep], obs, write=True)
            self.log(self._progress(result, len(goals)))
        summary = summarize(self.folder.done, time.monotonic() - t_wall)
        self.log("summary: " + summary.line())
        return summary

    def _replay(self, goals, obs):
        """Re-drive the finished episodes without writing, so the robot, obstacles and noise are where an
        uninterrupted run would have them; a line that does not reproduce means the run is not resumable."""
        self.log(f"resuming: replaying {len(goals)} finished episodes to restore the simulator state")
        for ep, goal in enumerate(goals):
            result, obs = self._episode(ep, goal, obs, write=False)
            if result.line() != self.folder.done[ep].line():
                raise RunFolderError(
                    f"resume: episode {ep} does not reproduce ({result.line()!r} now, "
                    f"{self.folder.done[ep].line()!r} in {self.folder.path}/episodes.txt); "
                    f"resume needs lockstep mode and a freshly reset simulator, or start with overwrite")
        return obs

    def _reset(self):
        self.backend.reset_simulation()
        return self.backend.wait_observation()

    def _episode(self, ep, goal, obs, write: bool):
        gx, gy = float(goal[0]), float(goal[1])
        self.backend.delete_goal()
        self.backend.spawn_goal(gx, gy)
        self.env.set_goal(gx, gy)
        ranges, pose, t0 = obs
        if write and self.on_goal:
            self.on_goal(ep, gx, gy, t0)
        steps = self.folder.steps(ep) if write else None
        try:
            self._record(steps, pose, t0)
            outcome, t = "timeout", t0
            state, collided, reached = self.env.observe(ranges, pose)
            for _ in range(self.max_steps):
                if reached or collided:
                    break
                v, w = self.env.command(self.policy(state))
                self.backend.send_cmd(v, w)
                obs = self.backend.wait_observation()
                ranges, pose, t = obs
                self._record(steps, pose, t)
                state, collided, reached = self.env.observe(ranges, pose)
            if reached:
                outcome = "goal"  # a goal on the collision step counts as reached, as in the reference reward
            elif collided:
                outcome = "collision"
            result = EpisodeResult(ep, gx, gy, t - t0, outcome)
        except BaseException:
            if steps is not None:
                steps.discard()
            raise
        if write:
            with self.deferred():
                self.folder.finish_episode(result, steps)
                if self.on_result:
                    self.on_result(result)
        if outcome != "goal" or self.reset_each_episode:
            obs = self._reset()
        return result, obs

    def _record(self, steps, pose, t):
        if steps is not None:
            steps.add((pose[0], pose[1]), self.obstacles(pose, t), t)

    def _progress(self, r: EpisodeResult, total: int) -> str:
        done = self.folder.done
        ok = sum(x.succeeded for x in done)
        return (f"[{r.episode + 1}/{total}] goal ({r.goal_x:+.2f}, {r.goal_y:+.2f}): {r.outcome:9s} "
                f"{r.travel_time:6.1f} s | success so far {ok}/{len(done)}")
