"""Benchmark (not a test): what does the Gymnasium API cost per env step? Figures printed and written to --out
(default bench/results/gym_api.json).

    .venv/bin/python bench/bench_gym_api.py [--preset stage_1] [--steps 5000] [--rounds 5]

Side by side in one process, in interleaved rounds (ours, TB3NavEnv, gymnasium.make, ours, ...), the same seed and
the same action sequence, so all three drive the very same episodes (tests/test_gym_env.py checks the states are
equal bit for bit):
- ours: envs/engine.Env.step over inprocess.make_env (what the training loop calls), reset when `ended`;
- gym: TB3NavEnv.step (the Gymnasium API: the engine, the checks and the info dict), reset on terminated/truncated;
- gym.make: the same through gymnasium.make's default wrappers (PassiveEnvChecker, OrderEnforcing).
The figure is the median over rounds of wall µs per step (resets included) and the overhead of each API over ours in
µs per step and in %.
"""
from __future__ import annotations

import argparse
import json
import statistics
import sys
import time
from pathlib import Path

import numpy as np

import turtlebot3_dqn  # noqa: F401  (first, as every entry point)
import gymnasium as gym
from turtlebot3_dqn.envs.gym_env import NAV_ID, TB3NavEnv
from turtlebot3_dqn.envs.inprocess import make_env
from turtlebot3_dqn.tasks.preset import load_task

ROOT = Path(__file__).resolve().parents[1]
SEED = 0


def run_ours(task, actions) -> tuple[float, float]:
    env = make_env(task, seed=SEED, noise_seeding="per_reset")
    try:
        t0 = time.perf_counter()
        env.reset()
        total = 0.0
        for a in actions:
            _s, r, _t = env.step(a)
            total += r
            if env.ended:
                env.reset()
        return time.perf_counter() - t0, total
    finally:
        env.backend.close()


def run_gym(env, actions) -> tuple[float, float]:
    try:
        t0 = time.perf_counter()
        env.reset(seed=SEED)
        total = 0.0
        for a in actions:
            _o, r, term, trunc, _i = env.step(a)
            total += r
            if term or trunc:
                env.reset()
        return time.perf_counter() - t0, total
    finally:
        env.close()


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--preset", default="stage_1")
    ap.add_argument("--steps", type=int, default=5000, help="env steps per run (default 5000)")
    ap.add_argument("--rounds", type=int, default=5, help="interleaved rounds (default 5)")
    ap.add_argument("--out", default=str(ROOT / "bench" / "results" / "gym_api.json"))
    a = ap.parse_args(argv)
    task = load_task(a.preset)
    actions = [int(x) for x in np.random.default_rng(0).integers(0, task.action_size, a.steps)]
    seconds: dict[str, list[float]] = {"ours": [], "gym": [], "gym_make": []}
    totals: dict[str, float] = {}
    for r in range(a.rounds):
        runs = (("ours", lambda: run_ours(task, actions)),
                ("gym", lambda: run_gym(TB3NavEnv(task=task), actions)),
                ("gym_make", lambda: run_gym(gym.make(NAV_ID, preset=a.preset), actions)))
        for name, fn in runs:
            sec, total = fn()
            seconds[name].append(sec)
            totals[name] = total
        print(f"round {r + 1}: " + ", ".join(f"{k} {v[-1] / a.steps * 1e6:6.1f} us/step" for k, v in seconds.items()),
              flush=True)
    us = {k: statistics.median(v) / a.steps * 1e6 for k, v in seconds.items()}
    result = {"preset": a.preset, "steps": a.steps, "rounds": a.rounds, "seconds": seconds,
              "us_per_step": us,
              "overhead_us_per_step": {k: us[k] - us["ours"] for k in ("gym", "gym_make")},
              "overhead_percent": {k: 100.0 * (us[k] - us["ours"]) / us["ours"] for k in ("gym", "gym_make")},
              "same_episodes": len({round(v, 9) for v in totals.values()}) == 1, "reward_sums": totals}
    print(f"{a.preset}, median of {a.rounds} rounds of {a.steps} steps: ours {us['ours']:.1f} us/step; "
          f"TB3NavEnv.step {us['gym']:.1f} (+{result['overhead_us_per_step']['gym']:.1f} us, "
          f"{result['overhead_percent']['gym']:+.1f} %); gymnasium.make {us['gym_make']:.1f} "
          f"(+{result['overhead_us_per_step']['gym_make']:.1f} us, {result['overhead_percent']['gym_make']:+.1f} %); "
          f"same episodes: {result['same_episodes']}")
    Path(a.out).parent.mkdir(parents=True, exist_ok=True)
    Path(a.out).write_text(json.dumps(result, indent=2) + "\n")
    return 0 if result["same_episodes"] else 1


if __name__ == "__main__":
    sys.exit(main())
