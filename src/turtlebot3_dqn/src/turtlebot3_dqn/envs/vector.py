"""N environments of one task in one process, stepped together: what train_multi and the batched tools drive.

    venv = VectorEnv(task, seeds=[0, 1, 2])     # three in-process simulators, seeded 0, 1, 2
    states = venv.reset()                       # [3, state_size]
    states, rewards, terminals = venv.step([2, 2, 0])
    venv.ended                                  # [3] bool: whose episode ended in that step (reset those)

Environment i is exactly `inprocess.make_env(task, seed=seeds[i], ...)`: the same scans, poses, collisions, resets,
scripted motions and noise for the same seed and actions (tests/test_vector_env.py checks this for every stage and a
wander world), because it *is* one: its own simulator, with its own pair of PyBullet worlds at the world's own
coordinates. The layout was chosen by measurement (bench/bench_vector_layout.py): putting the N worlds into one
PyBullet client, kept apart by collision-filter groups, gives the same ray hits bit for bit, but Bullet tests every
ray against every body whose box it crosses before the filter rejects it, so at N = 10 its scans took 5.3-6.0x as
long (stages 1, 3, 4; 2026-12-20, load about 2). A ray costs about 2 us whatever the batch, so one rayTestBatch per
environment loses nothing; what is batched across environments is everything above the simulator (the forward
pass, the update, the bookkeeping: learning/multi_seed.py).
"""
from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from turtlebot3_dqn.envs.engine import Env
from turtlebot3_dqn.envs.inprocess import make_env
from turtlebot3_dqn.tasks.preset import Task, require_task

__all__ = ["VectorEnv", "make_env"]


class VectorEnv:
    """`len(seeds)` engine.Env of `task`, each over its own in-process simulator (see the module docstring)."""

    def __init__(self, task: Task, seeds: Sequence[int], noise_seeding: str = "per_reset", world=None, **env_kw):
        self.task = require_task(task, "VectorEnv")
        self.seeds = [int(s) for s in seeds]
        self.envs: list[Env] = []
        try:
            for seed in self.seeds:
                self.envs.append(make_env(self.task, seed=seed, noise_seeding=noise_seeding, world=world, **env_kw))
        except BaseException:
            self.close()
            raise
        self.num_envs = len(self.envs)
        self.ended = np.zeros(self.num_envs, bool)

    @classmethod
    def of(cls, envs: Sequence[Env]) -> VectorEnv:
        """A VectorEnv over envs made elsewhere (one per seed of train_multi's lanes, say)."""
        venv = cls.__new__(cls)
        venv.envs = list(envs)
        venv.task = venv.envs[0].task
        venv.seeds = []
        venv.num_envs = len(venv.envs)
        venv.ended = np.zeros(venv.num_envs, bool)
        return venv

    def _indices(self, indices) -> list[int]:
        return list(range(self.num_envs)) if indices is None else [int(i) for i in indices]

    def reset(self, indices=None) -> np.ndarray:
        """Reset the environments `indices` (default all); their first states, stacked."""
        idx = self._indices(indices)
        states = [self.envs[i].reset() for i in idx]
        self.ended[idx] = False
        return np.stack(states)

    def step(self, actions, indices=None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """One action per environment of `indices` (default all), in that order: (states, rewards, terminals);
        `ended` says whose episode ended (a collision, a goal that ends it, or the step limit: a timeout is ended
        but not terminal)."""
        idx = self._indices(indices)
        if len(actions) != len(idx):
            raise ValueError(f"VectorEnv.step: {len(actions)} actions for {len(idx)} environments")
        states, rewards, terminals = [], np.empty(len(idx)), np.empty(len(idx), bool)
        for j, (i, action) in enumerate(zip(idx, actions)):
            env = self.envs[i]
            state, rewards[j], terminals[j] = env.step(int(action))
            states.append(state)
            self.ended[i] = env.ended
        return np.stack(states), rewards, terminals

    def close(self) -> None:
        for env in self.envs:
            env.backend.close()
