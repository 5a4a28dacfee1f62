"""Train K seeds of one preset in one process: K in-process simulators stepped in turn, one batched update for all.

    python -m turtlebot3_dqn.train_multi --preset stage_1 --algo d3qn --seeds 0 1 2 3 --episodes 150 \\
        --save-dir runs/d3qn_s1_multi          (seed s writes runs/d3qn_s1_multi/seed_<s>/)

Each seed is a FastAgent (`train --fast`'s update rule and numbers) with its own env, simulator, replay and
generators; their networks are rows of one batched_q.BatchedQNetworks, so a tick is: one batched forward for the K
actions, K env steps, one batched update of the seeds whose replay is ready. A seed's numbers depend only on its
seed (every batched op works network by network), and re-running the same command gives the same files bit for bit.
Each save dir is a normal one (training.csv, `<preset>_<episode|latest>.{pt,json}`, TensorBoard events) that
`evaluate`, `tb3_drl.py` and `train --resume` (without --fast: a new stream) read; `wall_seconds` of a row is the
shared process's wall time for that episode. Not here: --resume, --stop-at-success, --plateau.
"""
from __future__ import annotations

import argparse
import shlex
import sys
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

from turtlebot3_dqn.learning.batched_q import BatchedQNetworks
from turtlebot3_dqn.learning.checkpoint import CheckpointError, save_checkpoint
from turtlebot3_dqn.learning.config import (
    MULTI_OPTIONS,
    TrainConfig,
    add_arguments,
    add_task_arguments,
    config_of_args,
    task_of_args,
)
from turtlebot3_dqn.learning.fast_agent import FastAgent
from turtlebot3_dqn.learning.train_loop import (
    CSV_NAME,
    EventLog,
    _open_csv,
    checkpoint_name,
    open_save_dir,
    record_episode,
)
from turtlebot3_dqn.tasks.preset import TaskError


class Lane:
    """One seed's training: its agent, env, save dir and the episode under way."""

    def __init__(self, cfg: TrainConfig, agent: FastAgent, env, log):
        self.cfg, self.agent, self.env, self.log = cfg, agent, env, log
        self.task = cfg.task
        self.save_dir, self.lock = open_save_dir(cfg)
        self.csv = _open_csv(self.save_dir / CSV_NAME, 1)
        self.events = EventLog(self.save_dir, 1, log) if cfg.tensorboard else None
        self.episode, self.done_episode, self.env_steps = 1, 0, 0
        self.active = True
        self.begin()

    def begin(self) -> None:
        self.state = self.env.reset()
        self.score = 0.0
        self.max_qs: list[float] = []
        self.epsilon, self.t0 = self.agent.epsilon, time.monotonic()

    def act(self, q_row: np.ndarray) -> int:
        """Agent.act's epsilon-greedy choice, given the state's Q row from the batched forward pass."""
        agent = self.agent
        agent.q_value = q_row
        self.max_qs.append(float(np.max(q_row)))
        if agent.rng.random() <= agent.epsilon:
            return int(agent.rng.integers(agent.action_size))
        return int(np.argmax(q_row))

    def step(self, action: int) -> None:
        next_state, reward, terminal = self.env.step(action)
        self.agent.remember(self.state, action, reward, next_state, terminal)
        self.score += reward
        self.state = next_state

    def after_update(self) -> None:
        """train_loop.run_episode's end of a step, and at an episode's end what train_loop._train does with it."""
        if not self.env.ended:
            self.agent.global_step += 1
            return
        agent, env, e = self.agent, self.env, self.episode
        agent.end_episode()
        row = {"score": self.score, "max_q": float(np.mean(self.max_qs)), "steps": env.steps,
               "goals": env.goals_reached, "outcome": env.outcome, "sim_seconds": env.stamp}  # as run_episode's
        record_episode(row, e, self.epsilon, time.monotonic() - self.t0, self.csv, self.events, agent.last_loss)
        self.env_steps += env.steps
        self.done_episode = e
        self.log(f"seed {agent.seed} ep {e}/{self.cfg.episodes} score {row['score']:.2f} goals {row['goals']} "
                 f"{row['outcome']} steps {row['steps']} eps {self.epsilon:.3f}")
        if self.cfg.save_every and e % self.cfg.save_every == 0:
            self.save(e)
        self.episode += 1
        if self.episode > self.cfg.episodes:
            self.active = False
        else:
            self.begin()

    def save(self, episode: int) -> None:
        for name in (episode, "latest"):
            save_checkpoint(self.agent, checkpoint_name(self.save_dir, self.task, name), episode, self.cfg.command,
                            extra={"fast": True, "trainer": "train_multi"})
        self.saved = episode

    def close(self) -> None:
        if self.done_episode and getattr(self, "saved", None) != self.done_episode:
            self.save(self.done_episode)
        self.csv.close()
        if self.events is not None:
            self.events.close()
        self.lock.release()
        self.env.backend.close()


def train_lanes(lanes: list, networks: BatchedQNetworks) -> None:
    """Tick all active lanes until each has run its episodes: K actions from one forward, K env steps, one update."""
    while True:
        active = [lane for lane in lanes if lane.active]
        if not active:
            return
        q = networks.q_rows(np.stack([lane.state for lane in lanes]))  # finished lanes: rows left unused
        for lane in active:
            lane.step(lane.act(q[lane.agent.row]))
        ready = [lane for lane in active if lane.agent.ready_to_train()]
        if ready:
            picks = [lane.agent.minibatch() for lane in ready]
            rows = [lane.agent.row for lane in ready]
            networks.update([b for b, _ in picks], [t for _, t in picks],
                            None if len(rows) == networks.k else rows)
        for lane in active:
            lane.after_update()


def parse_args(argv=None):
    """The task flags and the TrainConfig fields of MULTI_OPTIONS (as train.py's), --seeds and --quiet."""
    p = argparse.ArgumentParser(prog="python -m turtlebot3_dqn.train_multi", description=__doc__.split("\n\n")[0])
    add_task_arguments(p, "override a preset field, e.g. learning.optimizer.lr=0.001 (repeatable; the checkpoints "
                          "record the result)")
    p.add_argument("--seeds", type=int, nargs="+", required=True, help="one agent per seed, e.g. --seeds 0 1 2 3")
    add_arguments(p, MULTI_OPTIONS, required=("save_dir",), argparse_requires=True,
                  notes={"save_dir": "; seed s writes SAVE_DIR/seed_<s>/"})
    p.add_argument("--quiet", action="store_true", help="no progress line per episode")
    args = p.parse_args(argv)
    if len(set(args.seeds)) != len(args.seeds):
        p.error("--seeds: each seed once")
    if args.episodes < 1 or args.save_every < 0:
        p.error("--episodes must be >= 1 and --save-every >= 0")
    return args


def main(argv=None) -> int:
    args = parse_args(argv)
    command = "python -m turtlebot3_dqn.train_multi " + shlex.join(sys.argv[1:] if argv is None else list(argv))
    try:
        task = task_of_args(args)
        agents = FastAgent.group(task, args.algorithm, args.seeds)
        networks = agents[0].networks
    except (TaskError, ValueError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    from turtlebot3_dqn.envs.inprocess import make_env  # here, not at the top: imports pybullet; after the checks
    log = (lambda msg: None) if args.quiet else (lambda msg: print(msg, flush=True))
    lanes = []
    t0 = time.monotonic()
    shared = config_of_args(args, task, MULTI_OPTIONS, command, fast=True)
    try:
        for agent in agents:
            cfg = replace(shared, seed=agent.seed, save_dir=str(Path(args.save_dir) / f"seed_{agent.seed}"))
            env = make_env(task, seed=agent.seed, noise_seeding=cfg.noise_seeding, world=cfg.world or None)
            try:
                lanes.append(Lane(cfg, agent, env, log))
            except BaseException:
                env.backend.close()
                raise
        t0 = time.monotonic()
        train_lanes(lanes, networks)
    except CheckpointError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("interrupted; saving each seed's last finished episode", file=sys.stderr)
        return_code = 130
    else:
        return_code = 0
    finally:
        wall = time.monotonic() - t0
        for lane in lanes:
            lane.close()
    steps = sum(lane.env_steps for lane in lanes)
    print(f"{'done' if return_code == 0 else 'interrupted'}: {len(lanes)} seeds, episodes 1.."
          f"{max((lane.done_episode for lane in lanes), default=0)}, {steps} steps in {wall:.1f} s "
          f"({steps / max(wall, 1e-9):.0f} steps/s); save dirs {args.save_dir}/seed_*", flush=True)
    return return_code


if __name__ == "__main__":
    sys.exit(main())
