"""Benchmark (not a test): what does the Gymnasium API cost per env step? Figures printed and written to --out
(default bench/results/gym_api.json).

    .venv/bin/python bench/bench_gym_api.py [--preset stage_1] [--steps 5000] [--rounds 5]

Side by side in one process, in interleaved rounds (ours, TB3NavEnv, gymnasium.make, ours, ...), the same seed and
the same action sequence, so all three drive the very same episodes (tests/test_gym_env.py checks the states are
equal bit for bit):
- ours: envs/engine.Env.step over inprocess.make_env (what the training loop calls), reset when `ended`;
- gym: TB3NavEnv.step (the Gymnasium API: the engine, the checks and the info dict), reset on terminated/truncated;
- gym.make: the same through gymnasium.make's default wrappers (PassiveEnvChecker, OrderEnforcing).
Each run is timed in CPU seconds of this process (time.process_time: the simulator runs in process, and CPU time
does not count the waits for a core on a loaded machine) and in wall seconds. The figures: the median over rounds
of µs per step (the resets after an episode's end included; the first one and the simulator's construction not),
and the overhead of each API over ours as the median over rounds of the paired difference (same round) in µs per
step and in % of ours; and the CPU µs of building one step's info dict (TB3NavEnv._info, timed alone), the part of
the API's work that the noise of a loaded machine cannot hide.
"""
from __future__ import annotations

import argparse
import json
import os
import statistics
import sys
import time
from pathlib import Path

import gymnasium as gym
import numpy as np

import turtlebot3_dqn  # noqa: F401  (first, as every entry point)
from turtlebot3_dqn.envs.gym_env import NAV_ID, TB3NavEnv
from turtlebot3_dqn.envs.inprocess import make_env
from turtlebot3_dqn.tasks.preset import load_task

ROOT = Path(__file__).resolve().parents[1]
SEED = 0


def run_ours(task, actions) -> tuple[float, float, float]:
    env = make_env(task, seed=SEED, noise_seeding="per_reset")
    try:
        env.reset()  # the first reset outside the timing, as for the Gymnasium env (whose seeded reset builds the
        c0, t0 = time.process_time(), time.perf_counter()  # simulator: make_env here, also untimed)
        total = 0.0
        for a in actions:
            _s, r, _t = env.step(a)
            total += r
            if env.ended:
                env.reset()
        return time.process_time() - c0, time.perf_counter() - t0, total
    finally:
        env.backend.close()


def run_gym(env, actions) -> tuple[float, float, float]:
    try:
        env.reset(seed=SEED)
        c0, t0 = time.process_time(), time.perf_counter()
        total = 0.0
        for a in actions:
            _o, r, term, trunc, _i = env.step(a)
            total += r
            if term or trunc:
                env.reset()
        return time.process_time() - c0, time.perf_counter() - t0, total
    finally:
        env.close()


def info_cost_us(task, calls: int = 20000) -> float:
    """CPU µs of one TB3NavEnv._info() (the info dict every step builds: the bulk of what the API adds to a step)."""
    env = TB3NavEnv(task=task)
    try:
        env.reset(seed=SEED)
        env.step(0)
        c0 = time.process_time()
        for _ in range(calls):
            env._info()
        return (time.process_time() - c0) / calls * 1e6
    finally:
        env.close()


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--preset", default="stage_1")
    ap.add_argument("--steps", type=int, default=3000, help="env steps per run (default 3000)")
    ap.add_argument("--rounds", type=int, default=10, help="interleaved rounds (default 10)")
    ap.add_argument("--out", default=str(ROOT / "bench" / "results" / "gym_api.json"))
    a = ap.parse_args(argv)
    task = load_task(a.preset)
    actions = [int(x) for x in np.random.default_rng(0).integers(0, task.action_size, a.steps)]
    names = ("ours", "gym", "gym_make")
    cpu: dict[str, list[float]] = {k: [] for k in names}
    wall: dict[str, list[float]] = {k: [] for k in names}
    totals: dict[str, float] = {}
    for r in range(a.rounds):
        runs = (("ours", lambda: run_ours(task, actions)),
                ("gym", lambda: run_gym(TB3NavEnv(task=task), actions)),
                ("gym_make", lambda: run_gym(gym.make(NAV_ID, preset=a.preset), actions)))
        for name, fn in runs:
            c, w, total = fn()
            cpu[name].append(c / a.steps * 1e6)
            wall[name].append(w / a.steps * 1e6)
            totals[name] = total
        print(f"round {r + 1}: " + ", ".join(f"{k} {cpu[k][-1]:6.1f} us/step CPU ({wall[k][-1]:6.1f} wall)"
                                             for k in names), flush=True)
    med = {k: statistics.median(v) for k, v in cpu.items()}
    over = {k: statistics.median(x - y for x, y in zip(cpu[k], cpu["ours"])) for k in ("gym", "gym_make")}
    result = {"preset": a.preset, "steps": a.steps, "rounds": a.rounds, "timer": "process CPU time",
              "cpu_us_per_step": cpu, "wall_us_per_step": wall, "us_per_step": med,
              "wall_median_us_per_step": {k: statistics.median(v) for k, v in wall.items()},
              "overhead_us_per_step": over,
              "overhead_percent": {k: 100.0 * over[k] / med["ours"] for k in over},
              "same_episodes": len({round(v, 9) for v in totals.values()}) == 1, "reward_sums": totals,
              "info_dict_us": info_cost_us(task), "load_average": os.getloadavg()[0]}
    print(f"{a.preset}, medians of {a.rounds} rounds of {a.steps} steps (CPU time): ours {med['ours']:.1f} us/step; "
          f"TB3NavEnv.step {med['gym']:.1f} ({over['gym']:+.1f} us, {result['overhead_percent']['gym']:+.1f} %); "
          f"gymnasium.make {med['gym_make']:.1f} ({over['gym_make']:+.1f} us, "
          f"{result['overhead_percent']['gym_make']:+.1f} %); the info dict alone {result['info_dict_us']:.1f} us; "
          f"same episodes: {result['same_episodes']}; load "
          f"{result['load_average']:.1f}")
    Path(a.out).parent.mkdir(parents=True, exist_ok=True)
    Path(a.out).write_text(json.dumps(result, indent=2) + "\n")
    return 0 if result["same_episodes"] else 1


if __name__ == "__main__":
    sys.exit(main())
