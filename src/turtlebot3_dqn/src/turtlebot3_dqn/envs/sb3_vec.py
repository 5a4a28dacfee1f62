"""TB3NavEnv for Stable-Baselines3: its DummyVecEnv over N TB3NavEnv factories (SB3's own VecEnv, whatever
Gymnasium's vector API does).

    venv = sb3_vec_env("stage_1", n_envs=2, seed=0)     # env i: TB3NavEnv reset(seed=0 + i) at the first reset
    model = stable_baselines3.DQN("MlpPolicy", venv, seed=0)

SB3's VecEnv resets an environment in the step its episode ends (its own same-step rule): the step returns the
new episode's first observation, the last one is `info["terminal_observation"]`, and `info["TimeLimit.truncated"]`
marks a timeout (termination.max_steps), so that SB3's replay buffer bootstraps through it as our training does.
Each environment is wrapped in SB3's Monitor (episode reward and length in `info["episode"]`; a monitor.csv per
environment in `monitor_dir` when given).
"""
from __future__ import annotations

from stable_baselines3.common.env_util import make_vec_env
from stable_baselines3.common.vec_env import DummyVecEnv

from turtlebot3_dqn.envs.gym_env import TB3NavEnv


def sb3_vec_env(preset: str = "stage_1", n_envs: int = 1, seed: int | None = 0, overrides: dict | None = None,
                monitor_dir: str | None = None, **env_kw) -> DummyVecEnv:
    """`n_envs` TB3NavEnv(preset, overrides, **env_kw) in SB3's DummyVecEnv, seeded seed + i (None: fresh
    entropy)."""
    def make():
        return TB3NavEnv(preset, overrides, **env_kw)
    venv = make_vec_env(make, n_envs=n_envs, seed=seed, monitor_dir=monitor_dir, vec_env_cls=DummyVecEnv)
    assert isinstance(venv, DummyVecEnv)
    return venv
