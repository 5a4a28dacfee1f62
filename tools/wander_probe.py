#!/usr/bin/env python3
"""What a wander policy does at the end of its episode: one greedy episode of a checkpoint, then the actions of its
last steps, whether the robot was blocked by contact, the state's smallest sector, and the Q-values there.

    python tools/wander_probe.py CHECKPOINT.pt [CHECKPOINT.pt ...] [--world wander_test] [--seed 0] [--tail 100]

One line per checkpoint: the outcome and steps, the last TAIL greedy actions by name (with how often the action
changed from one step to the next: a policy that alternates rotate left / rotate right changes at every step), the
steps of that tail on which the robot was pressed against an obstacle (a commanded motion the simulator's contact
cut to nothing), the smallest sector of the last state, and the last state's Q-values by action. It tells a robot
that stops from one that dithers in place and from one held by a wall, which tools/wander_endings.py (positions
only) cannot.
"""
from __future__ import annotations

import argparse
import sys
from collections import Counter
from pathlib import Path

ACTION_NAMES = ("forward", "left turn", "right turn", "rotate left", "rotate right", "stop")  # seed 003's Table 4.1


def action_name(task, a: int) -> str:
    """The preset's action by name when it has seed 003's six (v, w) pairs, otherwise its index and pair."""
    v, w = task.actions[a]
    if len(task.actions) == len(ACTION_NAMES):
        return ACTION_NAMES[a]
    return f"{a} ({v:g}, {w:g})"


def probe(checkpoint, world: str | None = "wander_test", seed: int = 0, tail: int = 100) -> dict:
    """One greedy episode of `checkpoint` in `world` (None: the task's own) with simulator seed `seed`."""
    import numpy as np
    import torch

    from turtlebot3_dqn.envs.gym_env import TB3NavEnv
    from turtlebot3_dqn.learning.checkpoint import load_checkpoint

    agent, _ = load_checkpoint(checkpoint)
    env = TB3NavEnv(task=agent.task, world=world)
    try:
        state, info = env.reset(seed=seed)
        actions, blocked = [], []
        done = False
        while not done:
            a = int(agent.greedy_action(state))
            state, _, term, trunc, info = env.step(a)
            v_cmd, w_cmd = agent.task.actions[a]
            v, _, w = env.engine.backend.sim.robot_twist()
            blocked.append((v_cmd != 0.0 and v == 0.0) or (w_cmd != 0.0 and w == 0.0))
            actions.append(a)
            done = term or trunc
        with torch.no_grad():
            q = agent.online(torch.as_tensor(np.asarray(state), dtype=torch.float32)[None]).numpy()[0]
    finally:
        env.close()
    last = actions[-tail:]
    return {"outcome": info["outcome"], "steps": info["steps"],
            "tail": Counter(action_name(agent.task, a) for a in last),
            "changes": sum(1 for i in range(1, len(last)) if last[i] != last[i - 1]),
            "blocked": sum(blocked[-tail:]), "tail_steps": len(last),
            "min_sector": float(np.min(state)),
            "q": {action_name(agent.task, i): float(x) for i, x in enumerate(q)}}


def line(path, r: dict) -> str:
    acts = ", ".join(f"{name} {n}" for name, n in r["tail"].most_common())
    qs = ", ".join(f"{name} {x:.2f}" for name, x in r["q"].items())
    return (f"{path}: {r['outcome']} after {r['steps']} steps; last {r['tail_steps']} actions: {acts} "
            f"({r['changes']} changes); blocked on {r['blocked']}; smallest sector {r['min_sector']:.2f} m; "
            f"Q: {qs}")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("checkpoints", nargs="+", type=Path, help="model .pt files of wander trainings")
    ap.add_argument("--world", default="wander_test", help="the world driven (default wander_test)")
    ap.add_argument("--seed", type=int, default=0, help="the simulator's seed: its lidar noise (default 0)")
    ap.add_argument("--tail", type=int, default=100, help="the last steps summarised (default 100)")
    a = ap.parse_args(argv)
    if a.tail < 1:
        ap.error(f"--tail must be at least 1, got {a.tail}")
    if a.seed < 0:
        ap.error(f"--seed must be non-negative, got {a.seed}")
    from turtlebot3_dqn.learning.checkpoint import CheckpointError
    for path in a.checkpoints:
        try:
            print(line(path, probe(path, a.world, a.seed, a.tail)), flush=True)
        except (CheckpointError, ValueError, OSError) as e:
            print(f"wander_probe: {path}: {e}", file=sys.stderr)
            return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
