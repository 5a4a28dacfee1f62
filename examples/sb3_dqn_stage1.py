#!/usr/bin/env python3
"""Stable-Baselines3's DQN on a task preset (default: reference stage 1) through the Gymnasium API, evaluated on the
task's test goals with our own evaluation code, into a run folder that tb3_eval_gui reads and compares.

    python examples/sb3_dqn_stage1.py --out sb3_stage1 [--steps 60000] [--seed 0]
    tb3_eval_gui --report report/ sb3=sb3_stage1/eval ours=runs/s1

Writes into --out: `sb3_dqn_<preset>.zip` (model.save), `training.csv` (one row per training episode), `monitor/`
(SB3's Monitor CSV) and `eval/`, the run folder of `python -m turtlebot3_dqn.evaluate` (run.json, episodes.txt, one
step file per goal; runs.inprocess_run.run_policy with the model's greedy predict as the policy).

The hyper-parameters come from the preset (stage_1.yaml; learning/agent.py), mapped as closely as SB3's DQN allows:

| ours (reference DQN, stage_1.yaml)                     | SB3 DQN here                                             |
|--------------------------------------------------------|----------------------------------------------------------|
| RMSprop lr 0.00025, alpha 0.9, eps 1e-6                | optimizer_class RMSprop, the same lr, alpha, eps         |
| discount 0.99                                          | gamma 0.99                                               |
| batch 64, train from 64 transitions, 1 update per step | batch_size 64, learning_starts 64, train_freq 1, 1 step  |
| replay memory 1,000,000                                | buffer_size 1,000,000                                    |
| 26-64-64-5, ReLU, Dropout 0.2 after the trunk          | the same trunk as a features extractor (dropout on while |
|                                                        | fitting, off for actions and targets), net_arch [] head  |
| lecun_uniform weights, zero biases                     | the same, applied after SB3 builds the network           |
| epsilon 1.0, x0.99 per EPISODE down to 0.05            | linear per STEP from 1.0 to 0.05 over                    |
|                                                        | exploration_fraction x steps (--exploration-fraction)    |
| s' valued by the online net for the first 2000 steps,  | hard target copy every target_update_interval steps      |
| then by a target net copied at every episode end       | (--target-update; no online-valued phase)                |
| loss: MSE over the whole Q row (Keras predict-then-fit)| Huber (smooth L1) on the taken action's Q (SB3's own);   |
|                                                        | --loss mse: squared error on it (MSEDQN)                 |
| no gradient clipping                                   | max_grad_norm inf (no clipping)                          |
| timeout (step limit): not terminal                     | TimeLimit.truncated: bootstrapped (the same)             |
"""
from __future__ import annotations

import argparse
import csv
import math
import sys
import time
from importlib import metadata
from pathlib import Path

import torch
from stable_baselines3 import DQN
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.torch_layers import BaseFeaturesExtractor
from torch import nn

import turtlebot3_dqn  # noqa: F401  (first: pins torch's CPU kernels, see its docstring)
from turtlebot3_dqn.envs.sb3_vec import sb3_vec_env
from turtlebot3_dqn.learning.agent import ACTIVATIONS, lecun_uniform_
from turtlebot3_dqn.runs.folder import sha256_of
from turtlebot3_dqn.runs.inprocess_run import run_policy
from turtlebot3_dqn.runs.prepare import RunSetupError, recorded_path
from turtlebot3_dqn.tasks.preset import TaskError, load_task, overrides_of

ALGORITHM = "sb3_dqn"
TRAINING_COLUMNS = ("episode", "steps", "total_steps", "score", "goals", "outcome", "epsilon", "wall_seconds")


class ReferenceTrunk(BaseFeaturesExtractor):
    """The reference network's trunk (Dense-activation per hidden layer, then Dropout) as SB3's features extractor;
    SB3's q_net adds the linear output layer (net_arch=[])."""

    def __init__(self, observation_space, hidden=(64, 64), activation="relu", dropout=0.2):
        super().__init__(observation_space, features_dim=int(hidden[-1]))
        layers: list[nn.Module] = []
        width = int(observation_space.shape[0])
        for h in hidden:
            layers += [nn.Linear(width, int(h)), ACTIVATIONS[activation]()]
            width = int(h)
        if dropout:
            layers.append(nn.Dropout(dropout))
        self.trunk = nn.Sequential(*layers)

    def forward(self, observations: torch.Tensor) -> torch.Tensor:
        return self.trunk(observations)


class EpisodeLog(BaseCallback):
    """A training.csv row per finished episode (from SB3's Monitor and our info), and a progress line."""

    def __init__(self, path: Path, log=print, every: int = 20):
        super().__init__()
        self.path, self.log, self.every = path, log, every
        self.rows: list[dict] = []
        self.t0 = time.monotonic()

    def _on_training_start(self) -> None:
        self._file = open(self.path, "w", newline="")
        self._csv = csv.DictWriter(self._file, fieldnames=TRAINING_COLUMNS)
        self._csv.writeheader()

    def _on_step(self) -> bool:
        for info in self.locals["infos"]:
            ep = info.get("episode")
            if ep is None:
                continue
            row = {"episode": len(self.rows) + 1, "steps": int(ep["l"]), "total_steps": self.num_timesteps,
                   "score": round(float(ep["r"]), 4), "goals": info["goals_reached"], "outcome": info["outcome"],
                   "epsilon": round(float(self.model.exploration_rate), 6),
                   "wall_seconds": round(time.monotonic() - self.t0, 3)}
            self.rows.append(row)
            self._csv.writerow(row)
            self._file.flush()
            if len(self.rows) % self.every == 0:
                last = self.rows[-self.every:]
                self.log(f"episode {row['episode']}: steps {self.num_timesteps}, epsilon {row['epsilon']:.3f}, "
                         f"mean score {sum(r['score'] for r in last) / len(last):.1f}, goals "
                         f"{sum(r['goals'] for r in last)} in the last {len(last)} episodes, "
                         f"{row['wall_seconds']:.0f} s")
        return True

    def _on_training_end(self) -> None:
        self._file.close()


class MSEDQN(DQN):
    """SB3's DQN with the squared TD error as its loss (ours, and the reference's Keras `fit` with MSE), instead of
    SB3's fixed Huber loss: `--loss mse`. `train` is SB3 2.9's `DQN.train` with that one line changed. Huber's
    gradient is capped at 1 per sample, which with rewards of +-200 (goal, collision) makes a rare large TD error
    weigh as much as a small one."""

    def train(self, gradient_steps: int, batch_size: int = 100) -> None:
        self.policy.set_training_mode(True)
        self._update_learning_rate(self.policy.optimizer)
        losses = []
        for _ in range(gradient_steps):
            replay_data = self.replay_buffer.sample(batch_size, env=self._vec_normalize_env)  # type: ignore
            discounts = replay_data.discounts if replay_data.discounts is not None else self.gamma
            with torch.no_grad():
                next_q_values, _ = self.q_net_target(replay_data.next_observations).max(dim=1)
                target_q_values = (replay_data.rewards + (1 - replay_data.dones) * discounts *
                                   next_q_values.reshape(-1, 1))
            current_q_values = torch.gather(self.q_net(replay_data.observations), dim=1,
                                            index=replay_data.actions.long())
            loss = nn.functional.mse_loss(current_q_values, target_q_values)
            losses.append(loss.item())
            self.policy.optimizer.zero_grad()
            loss.backward()
            nn.utils.clip_grad_norm_(self.policy.parameters(), self.max_grad_norm)
            self.policy.optimizer.step()
        self._n_updates += gradient_steps
        self.logger.record("train/n_updates", self._n_updates, exclude="tensorboard")
        self.logger.record("train/loss", sum(losses) / len(losses))


LOSSES = {"huber": DQN, "mse": MSEDQN}


def make_model(task, venv, seed: int, exploration_fraction: float, target_update: int, loss: str = "huber") -> DQN:
    """SB3 DQN with the task's hyper-parameters, mapped as the module docstring's table says."""
    L, net, opt = task.learning, task.network, task.learning.optimizer
    if opt.name != "rmsprop":
        optimizer_class, optimizer_kwargs = ((torch.optim.Adam, {"betas": tuple(opt.betas), "eps": opt.eps})
                                             if opt.name == "adam" else (torch.optim.SGD, {"momentum": opt.momentum}))
    else:
        optimizer_class, optimizer_kwargs = torch.optim.RMSprop, {"alpha": opt.alpha, "eps": opt.eps}
    model = LOSSES[loss](
        "MlpPolicy", venv, learning_rate=opt.lr, buffer_size=L.memory_size, learning_starts=L.train_start,
        batch_size=L.batch_size, tau=1.0, gamma=L.discount, train_freq=1, gradient_steps=1,
        target_update_interval=target_update, exploration_fraction=exploration_fraction,
        exploration_initial_eps=L.epsilon.start, exploration_final_eps=L.epsilon.min, max_grad_norm=math.inf,
        policy_kwargs={"net_arch": [], "features_extractor_class": ReferenceTrunk,
                       "features_extractor_kwargs": {"hidden": tuple(net.hidden), "activation": net.activation,
                                                     "dropout": net.dropout},
                       "optimizer_class": optimizer_class, "optimizer_kwargs": optimizer_kwargs},
        seed=seed, device="cpu", verbose=0)
    with torch.no_grad():
        for m in model.policy.q_net.modules():
            if isinstance(m, nn.Linear):
                lecun_uniform_(m)
        model.policy.q_net_target.load_state_dict(model.policy.q_net.state_dict())
    return model


def greedy_policy(model: DQN):
    """policy(state) -> action: the model's deterministic predict (dropout off)."""
    def policy(state):
        action, _ = model.predict(state, deterministic=True)
        return int(action)
    return policy


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", required=True, help="folder for the model, training.csv and the eval run folder")
    ap.add_argument("--preset", default="stage_1", help="task preset (default stage_1)")
    ap.add_argument("--set", action="append", default=[], metavar="FIELD=VALUE", help="override a preset field")
    ap.add_argument("--steps", type=int, default=60000, help="training env steps (default 60000)")
    ap.add_argument("--seed", type=int, default=0, help="seeds SB3 (torch, exploration) and the env (default 0)")
    ap.add_argument("--exploration-fraction", type=float, default=0.3,
                    help="share of the steps over which epsilon falls linearly to its minimum (default 0.3)")
    ap.add_argument("--target-update", type=int, default=500,
                    help="steps between target-network copies (default 500: one full stage-1 episode)")
    ap.add_argument("--loss", choices=sorted(LOSSES), default="huber",
                    help="TD loss: huber (SB3's own, default) or mse (ours and the reference's; MSEDQN)")
    ap.add_argument("--goals", default="", help="test goals file (default: the task's test goals)")
    ap.add_argument("--max-steps", type=int, default=0, help="steps before a test timeout (0: the task's)")
    ap.add_argument("--eval-seed", type=int, default=0, help="seed of the evaluation's lidar noise (default 0)")
    ap.add_argument("--reset-each-episode", action="store_true", help="evaluate each goal from the spawn point")
    ap.add_argument("--no-eval", action="store_true", help="train and save only")
    ap.add_argument("--overwrite", action="store_true", help="replace an earlier eval run folder in --out")
    ap.add_argument("--threads", type=int, default=1, help="torch threads (default 1: the net is small)")
    ap.add_argument("--quiet", action="store_true", help="print only the summary")
    a = ap.parse_args(argv)
    log = (lambda m: print(m, flush=True) if m.startswith(("summary", "warning", "sb3_dqn")) else None) if a.quiet \
        else (lambda m: print(m, flush=True))
    try:
        overrides = overrides_of(a.set)
        task = load_task(a.preset, overrides)
    except TaskError as e:
        print(f"sb3_dqn_stage1: {e}", file=sys.stderr)
        return 2
    if a.steps < 1:
        print(f"sb3_dqn_stage1: --steps {a.steps} must be >= 1", file=sys.stderr)
        return 2
    torch.set_num_threads(a.threads)
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    venv = sb3_vec_env(a.preset, n_envs=1, seed=a.seed, overrides=overrides or None, monitor_dir=str(out / "monitor"))
    model = make_model(task, venv, a.seed, a.exploration_fraction, a.target_update, a.loss)
    t0 = time.monotonic()
    episodes = EpisodeLog(out / "training.csv", log)
    model.learn(total_timesteps=a.steps, callback=episodes)
    wall = time.monotonic() - t0
    venv.close()
    zip_path = out / f"{ALGORITHM}_{task.name}.zip"
    model.save(zip_path)
    log(f"sb3_dqn: trained {a.steps} steps ({len(episodes.rows)} episodes) in {wall:.1f} s; saved {zip_path}")
    if a.no_eval:
        return 0
    record = {"path": recorded_path(zip_path), "sha256": sha256_of(zip_path), "algorithm": ALGORITHM,
              "trained_preset": task.name, "trained_stage": task.stage, "episode": len(episodes.rows),
              "seed": a.seed, "steps": a.steps, "library": f"stable-baselines3 {metadata.version('stable-baselines3')}",
              "hyperparameters": {"exploration_fraction": a.exploration_fraction,
                                  "target_update_interval": a.target_update, "loss": a.loss,
                                  "overrides": overrides}}
    opts = {"model": str(zip_path), "out": str(out / "eval"), "goals": a.goals, "max_steps": a.max_steps,
            "reset_each_episode": a.reset_each_episode, "overwrite": a.overwrite, "label": ALGORITHM}
    command = "python examples/sb3_dqn_stage1.py " + " ".join(sys.argv[1:] if argv is None else argv)
    try:
        return run_policy(opts, task, greedy_policy(model), record, seed=a.eval_seed, log=log, command=command,
                          keep=(zip_path,))
    except RunSetupError as e:
        print(f"sb3_dqn_stage1: {e}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
