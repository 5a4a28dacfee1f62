"""The in-process simulator as a Gymnasium environment: `TB3NavEnv`, one task preset's training episodes.

    import gymnasium as gym
    env = gym.make("turtlebot3_dqn.envs.gym_env:tb3/Stage3-v0")      # imports this module, which registers the ids
    env = gym.make("turtlebot3_dqn.envs.gym_env:tb3/Nav-v0", preset="seed004_simple")
    obs, info = env.reset(seed=0)
    obs, reward, terminated, truncated, info = env.step(2)

Ids (registered when this module is imported): tb3/Stage1-v0 .. tb3/Stage4-v0 (the reference stages) and tb3/Nav-v0
(any preset: `preset=`, default stage_1; `overrides={"termination.max_steps": 50}` as `--set` does). Gymnasium 1.x
has no plugin entry points (the `gymnasium.envs` entry-point group of Gymnasium 0.2x is gone), so the "module:id" form
above, or importing this module first, is how an id outside gymnasium is found (docs/gym.md).

The episodes are exactly those of the engine (envs/engine.Env over envs/inprocess, the training loop's): after
`reset(seed=s)` the environment *is* `inprocess.make_env(task, seed=s, noise_seeding=...)` followed by its reset(),
so the same seed and actions give the same observations and rewards as our own training loop, bit for bit.
- observation: the task's state vector (float64, `observation_bounds`), action: Discrete(task.action_size), the
  index into task.actions;
- terminated: a collision, or a goal when the task ends the episode there (termination.goal_ends_episode: seed 004;
  the reference stages respawn the goal and go on: `info["event"] == "goal"`); truncated: the step limit
  (termination.max_steps) without either (a timeout: not terminal for learning; terminated instead with
  termination.timeout_is_failure, the ROS 2 presets);
- reset(seed=s) rebuilds the simulator, goal sampler and noise from s; reset() goes on with the next episode of
  the same generator (the reference's rule: the goal stays where the last episode left it, see Env.reset); the
  first reset() without a seed draws one from Gymnasium's `np_random` (fresh entropy);
- render_mode="rgb_array": a top view (envs/topview.py) of the world, the moving obstacles, the goal and the robot.
"""
from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from gymnasium.envs.registration import register, registry

from tb3_sim_bullet.robot import get_robot
from tb3_sim_bullet.world import load_world
from turtlebot3_dqn.envs.engine import Env
from turtlebot3_dqn.envs.inprocess import make_env
from turtlebot3_dqn.envs.topview import TopView, geometry_bounds
from turtlebot3_dqn.tasks.goals import GRID_STEPS, train_goals
from turtlebot3_dqn.tasks.preset import Task, load_task, require_task

if TYPE_CHECKING:
    from tb3_sim_bullet.free_space import FreeSpace

ENTRY_POINT = "turtlebot3_dqn.envs.gym_env:TB3NavEnv"
VECTOR_ENTRY_POINT = "turtlebot3_dqn.envs.gym_vector:TB3VectorEnv"
STAGE_IDS = {f"tb3/Stage{n}-v0": f"stage_{n}" for n in (1, 2, 3, 4)}
NAV_ID = "tb3/Nav-v0"
SEED_BOUND = 2**31  # a seed drawn for a first reset() without one: an int in [0, 2^31)
SCAN_PERIOD = 0.2  # s of sim time per step (one lidar scan in lockstep)


class ResetNeeded(RuntimeError):
    """step() or render() before the first reset(), or step() after the episode ended."""


def goal_points(task: Task) -> list[tuple[float, float]]:
    """Where the task's training goals can be: the first goal and the sampler's grid or list."""
    pts = [tuple(task.goals.first)]
    if not task.has_goal:
        return []
    if task.goals.sampler == "list":
        pts += [tuple(g) for g in train_goals(task)]
    elif task.goals.sampler == "free":
        pass  # inside the world's walls, which bound the distance already
    else:
        k0, k1 = GRID_STEPS[0] / 10.0, (GRID_STEPS[1] - 1) / 10.0
        pts += [(k0, k0), (k1, k1)]
    return pts


def observation_bounds(task: Task, world=None) -> tuple[np.ndarray, np.ndarray, list[str]]:
    """(low, high, names) of the task's state vector, from what tasks/state.py produces:
    - a beam (all, a front one, or a sector minimum of beams): in [float32(range_min), max(float32(range_max),
      state.clip)] of the robot's LDS: a finite reading is clamped to [range_min, range_max] in float32, +inf
      (nothing in range) reads as state.clip, -inf and NaN as range_min;
    - heading: in [-pi, pi] (wrapped once, rounded to 2 dp);
    - distance: in [0, the diagonal of the box around the world's shapes and the task's goals, rounded up]: robot
      and goal are both inside the walls of every shipped world;
    - obstacle_min_range: the beam bounds rounded to 2 dp (as the value is); obstacle_angle: a beam index,
      [0, beams - 1]."""
    lds = get_robot(task.robot).lds
    beam_low = float(np.float32(lds.range_min))
    beam_high = max(float(np.float32(lds.range_max)), float(task.state.clip))
    if task.state.kind == "sectors":
        names = [f"sector_{i}" for i in range(task.state.sectors)]
    elif task.state.kind == "front":
        names = [f"beam_{i}" for i in task.front_indices]  # the front beams keep their scan index
    else:
        names = [f"beam_{i}" for i in range(task.lidar.beams)]
    n = len(names)
    low, high = [beam_low] * n, [beam_high] * n
    x0, x1, y0, y1 = geometry_bounds(load_world(world or task.world).geometry())
    for gx, gy in goal_points(task):
        x0, x1, y0, y1 = min(x0, gx), max(x1, gx), min(y0, gy), max(y1, gy)
    diagonal = math.ceil(math.hypot(x1 - x0, y1 - y0) * 100) / 100 + 0.01
    extra = {"heading": (-math.pi, math.pi), "distance": (0.0, diagonal),
             "obstacle_min_range": (round(beam_low, 2), round(beam_high, 2)),
             "obstacle_angle": (0.0, float(task.lidar.beams - 1))}
    for e in task.state.extras:
        names.append(e)
        low.append(extra[e][0])
        high.append(extra[e][1])
    return np.array(low, np.float64), np.array(high, np.float64), names


class TB3NavEnv(gym.Env):
    """One task preset's training episodes over the in-process simulator (see the module docstring).

    `preset` (a name or .yaml path) with `overrides` ({"a.b": value}, as `--set`), or a resolved `task`; `world`
    replaces the task's world; `noise_seeding` as training's (`per_reset`: episode k sees the noise of (seed, k));
    `render_size` the side of the rendered image in pixels."""

    metadata = {"render_modes": ["rgb_array"], "render_fps": round(1 / SCAN_PERIOD)}

    def __init__(self, preset: str = "stage_1", overrides: dict | None = None, *, task: Task | None = None,
                 world: str | None = None, noise_seeding: str = "per_reset", render_mode: str | None = None,
                 render_size: int = 256):
        self.task = load_task(preset, overrides) if task is None else require_task(task, "TB3NavEnv")
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"TB3NavEnv: render_mode must be None or 'rgb_array', got {render_mode!r}")
        self.world = world
        self.noise_seeding = noise_seeding
        self.render_mode = render_mode
        self.render_size = int(render_size)
        low, high, self.observation_names = observation_bounds(self.task, world)
        self.observation_space = spaces.Box(low, high, dtype=np.float64)
        self.action_space = spaces.Discrete(self.task.action_size)
        self.engine: Env | None = None  # the episode engine of the current seed (built by reset)
        self.sim_seed: int | None = None
        self._view: TopView | None = None
        self._free_space: FreeSpace | None = None

    # ---- Gymnasium API
    def reset(self, *, seed: int | None = None,
              options: dict[str, Any] | None = None) -> tuple[np.ndarray, dict[str, Any]]:
        super().reset(seed=seed)
        if options:
            raise ValueError(f"TB3NavEnv.reset: no options are known, got {sorted(options)}")
        if seed is not None or self.engine is None:
            self._build(int(seed) if seed is not None else int(self.np_random.integers(SEED_BOUND)))
        assert self.engine is not None
        state = self.engine.reset()
        self._free_space = self.engine._free_space
        if self.engine.ended:  # a wander episode that starts in a collision (no shipped world spawns there)
            raise RuntimeError(f"TB3NavEnv: task {self.task.name}: the episode ended at reset "
                               f"({self.engine.outcome}): the robot's spawn pose is within collision range")
        return state, self._info()

    def step(self, action: Any) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        env = self.engine
        if env is None:
            raise ResetNeeded("TB3NavEnv.step: call reset() first")
        if env.ended:
            raise ResetNeeded(f"TB3NavEnv.step: the episode ended ({env.outcome}); call reset()")
        a = int(action)
        if not 0 <= a < self.task.action_size:
            raise ValueError(f"TB3NavEnv.step: action {action!r} is not in 0..{self.task.action_size - 1}")
        state, reward, terminal = env.step(a)
        terminated = bool(terminal)
        truncated = bool(env.ended and not terminal)
        return state, float(reward), terminated, truncated, self._info()

    def render(self) -> np.ndarray | None:
        if self.render_mode is None:
            gym.logger.warn("TB3NavEnv.render: no render_mode was given (render_mode='rgb_array' draws a top view)")
            return None
        env = self.engine
        if env is None:
            raise ResetNeeded("TB3NavEnv.render: call reset() first")
        if self._view is None:
            sim = env.backend.sim
            self._view = TopView(sim.world, get_robot(self.task.robot).reach(), self.render_size)
        goal = (env.goal_x, env.goal_y) if env.has_goal else None
        return self._view.frame(env.backend.sim, goal, self.task.termination.goal_range, env.exploration_points)

    def close(self) -> None:
        if self.engine is not None:
            self.engine.backend.close()
            self.engine = None

    # ---- helpers
    def _build(self, seed: int) -> None:
        """A fresh simulator, goal sampler and noise for `seed`: inprocess.make_env, as training builds it."""
        self.close()
        self.engine = make_env(self.task, seed=seed, noise_seeding=self.noise_seeding, world=self.world)
        self.sim_seed = seed
        # seed 003 case 3's free space (where exploration points are drawn) is a pure function of the world and
        # takes about 0.5 s: made by the first engine, handed to the next ones (the points come from the seed's rng)
        self.engine._free_space = self._free_space

    def _info(self) -> dict[str, Any]:
        assert self.engine is not None
        return self.info_of(self.engine, self.sim_seed)

    @staticmethod
    def info_of(env: Env, seed: int | None) -> dict[str, Any]:
        """The info of an engine's last reset or step: `outcome` ("goal", "collision", "timeout"; None while the
        episode runs), `event` (the step's "goal" or "collision", also a goal that does not end the episode),
        `goals_reached` (this episode), `steps`, `pose` (x, y, yaw) and `sim_time` (s) of the step's own
        observation (before the stop after a goal or collision), `goal` (x, y; None in a wander task) and the
        `seed` the simulator was built with."""
        x, y, yaw = env.step_pose
        return {"outcome": env.outcome, "event": env.last_event, "goals_reached": int(env.goals_reached),
                "steps": int(env.steps), "pose": (float(x), float(y), float(yaw)), "sim_time": float(env.step_stamp),
                "goal": (float(env.goal_x), float(env.goal_y)) if env.has_goal else None, "seed": seed}


def register_envs() -> None:
    """Register the ids (module docstring); once per process (gymnasium's registry is global)."""
    for env_id, preset in (*STAGE_IDS.items(), (NAV_ID, "stage_1")):
        if env_id not in registry:
            register(id=env_id, entry_point=ENTRY_POINT, vector_entry_point=VECTOR_ENTRY_POINT,
                     kwargs={"preset": preset})


register_envs()
