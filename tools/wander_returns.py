#!/usr/bin/env python3
"""What a wander task's reward pays for wandering: the return of policies that wander and of policies that stop,
from an episode's first state and from the first obstacle, at the discounts a DQN might train with.

    python tools/wander_returns.py PRESET [--world wander_train] [--seeds 3] [--discounts 0.8 0.99 1]
                                   [--checkpoint CHECKPOINT.pt ...]

A DQN learns the policy whose discounted return is largest, so if a policy that drives up to an obstacle and stops
there earns as much as one that wanders, the reward (at that discount) gives the learner no reason to wander. The
policies, driven in the task's own episodes (its reward, step limit and exploration points; simulator seeds 0 ..
SEEDS-1):
- `reactive`: the baseline of turtlebot3_dqn.runs.baselines (forward; rotate away when the front is within 0.5 m);
- `approach_stop`: the reactive policy until its first turn, then "stop" for the rest of the episode;
- `stop`: "stop" from the first step;
- `random`: uniform over the actions (the random baseline, seeded by the episode's seed);
- each `--checkpoint`: its greedy policy.
One markdown row per policy: steps, collisions, the undiscounted sum, and the return at each discount from the first
state and from the reactive policy's first turn (where turning away and stopping part), means over the seeds.
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np


def stop_action(task) -> int:
    """The task's action that neither drives nor turns."""
    for i, (v, w) in enumerate(task.actions):
        if v == 0.0 and w == 0.0:
            return i
    raise ValueError(f"wander_returns: task {task.name} has no stop action (0, 0) among {task.actions}")


class ApproachStop:
    """The reactive policy until it first turns away from something in front, then stop for good."""

    def __init__(self, task):
        from turtlebot3_dqn.runs.baselines import ReactivePolicy
        self.reactive = ReactivePolicy(task)
        self.stop = stop_action(task)
        self.stopped = False

    def __call__(self, state) -> int:
        if not self.stopped:
            a = self.reactive(state)
            if a == self.reactive.forward:
                return a
            self.stopped = True
        return self.stop


def policies(task, checkpoints) -> dict:
    """name -> a function of the episode's seed that makes a fresh policy (state -> action)."""
    from turtlebot3_dqn.runs.baselines import RandomPolicy, ReactivePolicy
    stop = stop_action(task)
    made = {"reactive": lambda _seed: ReactivePolicy(task),
            "approach_stop": lambda _seed: ApproachStop(task),
            "stop": lambda _seed: (lambda _state: stop),
            "random": lambda seed: RandomPolicy(task, seed)}
    if checkpoints:
        from turtlebot3_dqn.learning.checkpoint import load_checkpoint
        for path in checkpoints:
            agent, _ = load_checkpoint(path)
            made[str(path)] = lambda _seed, agent=agent: (lambda state: int(agent.greedy_action(state)))
    return made


def episode_rewards(env, policy, seed: int) -> tuple[np.ndarray, bool, list[int]]:
    """The rewards of one episode of `policy` from the spawn state with simulator seed `seed`, whether it ended in a
    collision, and its actions."""
    state, _ = env.reset(seed=seed)
    rewards, actions = [], []
    while True:
        a = policy(state)
        state, r, term, trunc, _ = env.step(a)
        rewards.append(r)
        actions.append(int(a))
        if term or trunc:
            return np.asarray(rewards), bool(term), actions


def discounted(rewards: np.ndarray, gamma: float) -> float:
    return float(np.sum(rewards * gamma ** np.arange(len(rewards))))


def returns(preset: str, world: str | None, seeds: int, discounts, checkpoints=()) -> dict:
    """name -> {"steps", "collisions", "sum", "G": [mean return from the first state at each discount],
    "G_turn": [mean return from the reactive policy's first turn, or None where the episode ended before it]} over
    seeds 0..seeds-1. The first turn is where the reactive and approach-and-stop policies part: the choice between
    turning away and stopping is made there, and their returns from the first state differ only by
    discount ** (that step) times the difference there."""
    from turtlebot3_dqn.envs.gym_env import TB3NavEnv
    env = TB3NavEnv(preset, world=world)
    try:
        made = policies(env.task, checkpoints)
        runs = {name: [episode_rewards(env, make(seed), seed) for seed in range(seeds)] for name, make in made.items()}
        forward = made["reactive"](0).forward
        first_turn = [next((k for k, a in enumerate(actions) if a != forward), None)
                      for _, _, actions in runs["reactive"]]
        out = {}
        for name, episodes in runs.items():
            late = [r[t:] for (r, _, _), t in zip(episodes, first_turn) if t is not None and t < len(r)]
            out[name] = {"steps": float(np.mean([len(r) for r, _, _ in episodes])),
                         "collisions": sum(c for _, c, _ in episodes),
                         "sum": float(np.mean([r.sum() for r, _, _ in episodes])),
                         "G": [float(np.mean([discounted(r, g) for r, _, _ in episodes])) for g in discounts],
                         "G_turn": [float(np.mean([discounted(r, g) for r in late])) if late else None
                                    for g in discounts],
                         "first_turn": first_turn}
        return out
    finally:
        env.close()


def table(result: dict, discounts, seeds: int) -> str:
    head = ["policy", "steps", f"collisions ({seeds} episodes)", "sum of rewards"] + \
        [f"return at {g:g}" for g in discounts] + [f"from the first turn, at {g:g}" for g in discounts]
    rows = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for name, r in result.items():
        rows.append(f"| {name} | {r['steps']:.0f} | {r['collisions']} | {r['sum']:.1f} | "
                    + " | ".join(f"{x:.2f}" for x in r["G"]) + " | "
                    + " | ".join("-" if x is None else f"{x:.2f}" for x in r["G_turn"]) + " |")
    turns = next(iter(result.values()))["first_turn"]
    return "\n".join(rows) + f"\n\nThe reactive policy's first turn, per seed: step {turns} (None: it never turns)."


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("preset", help="a wander task's preset, e.g. seed003_case3")
    ap.add_argument("--world", default=None, help="the world driven (default: the task's own, its training world)")
    ap.add_argument("--seeds", type=int, default=3, help="episodes, with simulator seeds 0..N-1 (default 3)")
    ap.add_argument("--discounts", type=float, nargs="+", default=[0.8, 0.99, 1.0],
                    help="discounts of the returns (default 0.8 0.99 1)")
    ap.add_argument("--checkpoint", type=Path, action="append", default=[],
                    help="also a model's greedy policy (repeatable)")
    a = ap.parse_args(argv)
    if a.seeds < 1:
        ap.error(f"--seeds must be at least 1, got {a.seeds}")
    bad = [g for g in a.discounts if not 0.0 < g <= 1.0]
    if bad:
        ap.error(f"--discounts must lie in (0, 1], got {bad}")
    from turtlebot3_dqn.learning.checkpoint import CheckpointError
    try:
        result = returns(a.preset, a.world, a.seeds, a.discounts, a.checkpoint)
    except (CheckpointError, ValueError, OSError) as e:
        print(f"wander_returns: {e}", file=sys.stderr)
        return 2
    print(table(result, a.discounts, a.seeds))
    return 0


if __name__ == "__main__":
    sys.exit(main())
