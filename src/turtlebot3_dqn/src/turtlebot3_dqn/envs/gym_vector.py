"""N TB3NavEnv stepped together as a `gymnasium.vector.VectorEnv`, over envs/vector.VectorEnv (train_multi's).

    venv = TB3VectorEnv(num_envs=4, preset="stage_1")                # autoreset_mode=AutoresetMode.NEXT_STEP
    obs, infos = venv.reset(seed=0)                                    # env i is seeded 0 + i
    obs, rewards, terminations, truncations, infos = venv.step(actions)

Environment i after reset(seed=s) is TB3NavEnv after reset(seed=s + i) (a list of seeds gives each its own), so the
vector equals `gymnasium.vector.SyncVectorEnv` over N TB3NavEnv with the same autoreset mode, bit for bit
(tests/test_gym_env.py checks it), at the cost of one Python loop over the engines and none of the wrappers.

Autoreset (`metadata["autoreset_mode"]`, Gymnasium 1.x):
- NEXT_STEP (default, Gymnasium's): the step after an environment's episode ended resets it and ignores its action;
  that step returns its first observation with reward 0, terminated and truncated False;
- SAME_STEP: an environment whose episode ends is reset in the same step: the returned observation is the new
  episode's first, the last one is `infos["final_obs"][i]` and its info `infos["final_info"]` (masked by
  `infos["_final_obs"]`).
For Stable-Baselines3 use envs/sb3_vec.py (its VecEnv interface is another one).
"""
from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from gymnasium import spaces
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from turtlebot3_dqn.envs.gym_env import SEED_BOUND, TB3NavEnv, observation_bounds
from turtlebot3_dqn.envs.vector import VectorEnv as EngineVector
from turtlebot3_dqn.tasks.preset import Task, load_task, require_task

MODES = (AutoresetMode.NEXT_STEP, AutoresetMode.SAME_STEP)


class TB3VectorEnv(VectorEnv):
    """`num_envs` environments of one task (see the module docstring); the arguments are TB3NavEnv's."""

    def __init__(self, num_envs: int = 1, preset: str = "stage_1", overrides: dict | None = None, *,
                 task: Task | None = None, world: str | None = None, noise_seeding: str = "per_reset",
                 autoreset_mode: AutoresetMode | str = AutoresetMode.NEXT_STEP, render_mode: str | None = None):
        if num_envs < 1:
            raise ValueError(f"TB3VectorEnv: num_envs must be >= 1, got {num_envs}")
        mode = AutoresetMode(autoreset_mode)
        if mode not in MODES:
            raise ValueError(f"TB3VectorEnv: autoreset_mode must be one of {[m.value for m in MODES]}, got "
                             f"{mode.value}")
        if render_mode is not None:
            raise ValueError("TB3VectorEnv: no render_mode (render one TB3NavEnv instead)")
        self.task = load_task(preset, overrides) if task is None else require_task(task, "TB3VectorEnv")
        self.num_envs = int(num_envs)
        self.world, self.noise_seeding = world, noise_seeding
        self.autoreset_mode = mode
        self.metadata = {"autoreset_mode": mode, "render_modes": []}
        self.render_mode = None
        low, high, _names = observation_bounds(self.task, world)
        self.single_observation_space = spaces.Box(low, high, dtype=np.float64)
        self.single_action_space = spaces.Discrete(self.task.action_size)
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self.engines: EngineVector | None = None
        self.seeds: list[int] = []
        self._pending = np.zeros(self.num_envs, bool)  # NEXT_STEP: reset at the next step

    def reset(self, *, seed: int | Sequence[int] | None = None,
              options: dict[str, Any] | None = None) -> tuple[np.ndarray, dict[str, Any]]:
        super().reset(seed=seed if isinstance(seed, int) or seed is None else None)
        if options:
            raise ValueError(f"TB3VectorEnv.reset: no options are known, got {sorted(options)}")
        if seed is not None or self.engines is None:
            if seed is None:
                seed = int(self.np_random.integers(SEED_BOUND))
            seeds = [int(seed) + i for i in range(self.num_envs)] if isinstance(seed, int) else [int(s) for s in seed]
            if len(seeds) != self.num_envs:
                raise ValueError(f"TB3VectorEnv.reset: {len(seeds)} seeds for {self.num_envs} environments")
            self.close_extras()
            self.engines = EngineVector(self.task, seeds, noise_seeding=self.noise_seeding, world=self.world)
            self.seeds = seeds
        obs = self.engines.reset()
        self._pending[:] = False
        infos: dict[str, Any] = {}
        for i in range(self.num_envs):
            infos = self._add_info(infos, self._info(i), i)
        return obs, infos

    def step(self, actions: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict[str, Any]]:
        if self.engines is None:
            raise RuntimeError("TB3VectorEnv.step: call reset() first")
        actions = np.asarray(actions)
        if actions.shape != (self.num_envs,):
            raise ValueError(f"TB3VectorEnv.step: expected {self.num_envs} actions, got shape {actions.shape}")
        if not self.action_space.contains(actions.astype(self.action_space.dtype)):
            raise ValueError(f"TB3VectorEnv.step: actions {actions.tolist()} are not all in "
                             f"0..{self.task.action_size - 1}")
        n = self.num_envs
        obs = np.empty((n, self.task.state_size), np.float64)
        rewards, terminations, truncations = np.zeros(n), np.zeros(n, bool), np.zeros(n, bool)
        reset = np.flatnonzero(self._pending)
        alive = np.flatnonzero(~self._pending)
        if len(reset):
            obs[reset] = self.engines.reset(reset)
        if len(alive):
            obs[alive], rewards[alive], terminations[alive] = self.engines.step(actions[alive], alive)
            truncations[alive] = self.engines.ended[alive] & ~terminations[alive]
        infos: dict[str, Any] = {}
        ended = terminations | truncations
        for i in range(n):
            info = self._info(i)
            if ended[i] and self.autoreset_mode == AutoresetMode.SAME_STEP:
                final_obs = obs[i].copy()
                obs[i] = self.engines.reset([i])[0]
                info = dict(self._info(i), final_obs=final_obs, final_info=info)
            infos = self._add_info(infos, info, i)
        if self.autoreset_mode == AutoresetMode.NEXT_STEP:
            self._pending = ended
        return obs, rewards, terminations, truncations, infos

    def _info(self, i: int) -> dict[str, Any]:
        assert self.engines is not None
        env = self.engines.envs[i]
        return TB3NavEnv.info_of(env, self.seeds[i])

    def close_extras(self, **kwargs: Any) -> None:
        if self.engines is not None:
            self.engines.close()
            self.engines = None
