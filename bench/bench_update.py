"""Benchmark (not a test): the cost of one batched double-DQN update per network, and its arithmetic floor.
Figures printed and written to bench/results/update.json.

    .venv/bin/python bench/bench_update.py [--ks 1 4 10 20] [--updates 300] [--stage stage_3] [--algo d3qn]

For each kernel pin (the AVX2 paths turtlebot3_dqn pins, the portable paths it pinned before, and the CPU's own),
in its own process (both libraries read the setting at their first call) and in interleaved rounds: K networks of
the stage's D3QN, replays of random transitions, the target network in use, then `--updates` batched updates
(batched_q.BatchedQNetworks.update, minibatch sampling included) timed per network. The floor is the update's
multiply-adds at batch 64 (trunk over s and s', head over s, s' and the dropped-out s, target net over s',
backward), in FLOP per network, and the time it takes at the rate the same process measures for one large
float32 matrix product (its achievable GEMM rate on one core).
"""
from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PINS = {"avx2 (pinned)": {"ATEN_CPU_CAPABILITY": "avx2", "MKL_CBWR": "AVX2"},
        "portable (pinned before)": {"ATEN_CPU_CAPABILITY": "default", "MKL_CBWR": "COMPATIBLE"},
        "cpu's own": {"ATEN_CPU_CAPABILITY": "avx512", "MKL_CBWR": "AUTO"}}

CHILD = r"""
import json, sys, time
import numpy as np
import turtlebot3_dqn  # noqa: F401  (the pin, unless the environment set it)
import torch
torch.set_num_threads(1)
from turtlebot3_dqn.learning.fast_agent import FastAgent
from turtlebot3_dqn.tasks.preset import load_task
stage, algo, ks, updates = sys.argv[1], sys.argv[2], [int(k) for k in sys.argv[3].split(",")], int(sys.argv[4])
task = load_task(stage)
out = {"capability": torch.backends.cpu.get_cpu_capability(), "per_network_us": {}}
for k in ks:
    agents = FastAgent.group(task, algo, list(range(k)))
    net = agents[0].networks
    rng = np.random.default_rng(0)
    n = task.state_size
    for a in agents:
        for _ in range(2000):
            a.remember(rng.random(n), int(rng.integers(task.action_size)), float(rng.random()), rng.random(n), False)
        a.global_step = 10 ** 6
    def tick():
        picks = [a.minibatch() for a in agents]
        net.update([b for b, _ in picks], [t for _, t in picks])
    for _ in range(20):
        tick()
    t = time.perf_counter()
    for _ in range(updates):
        tick()
    out["per_network_us"][str(k)] = (time.perf_counter() - t) / updates / k * 1e6
a, b = torch.rand(512, 512), torch.rand(512, 512)
for _ in range(3):
    a @ b
t = time.perf_counter()
for _ in range(50):
    a @ b
out["gemm_gflops"] = 2 * 512 ** 3 * 50 / (time.perf_counter() - t) / 1e9
print(json.dumps(out))
"""


def update_flops(task, batch: int = 64) -> int:
    """Multiply-adds x 2 of one update of one network (batched_q._update's passes)."""
    n, hidden, width = task.state_size, list(task.network.hidden), task.action_size + 1  # dueling head: V and A
    trunk = sum(i * o for i, o in zip([n] + hidden[:-1], hidden))
    head = hidden[-1] * width
    forward = 2 * batch * trunk + 3 * batch * head   # trunk over s, s'; head over s, s', dropped-out s
    target = batch * (trunk + head)                  # the target network over s'
    backward = 2 * batch * (trunk + head)            # weight and input gradients (the first layer's input: skipped)
    return 2 * (forward + target + backward)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--ks", type=int, nargs="+", default=[1, 4, 10, 20])
    ap.add_argument("--updates", type=int, default=300)
    ap.add_argument("--rounds", type=int, default=2)
    ap.add_argument("--stage", default="stage_3")
    ap.add_argument("--algo", default="d3qn")
    ap.add_argument("--out", default=str(ROOT / "bench" / "results" / "update.json"))
    args = ap.parse_args(argv)
    import turtlebot3_dqn  # noqa: F401
    from turtlebot3_dqn.tasks.preset import load_task
    task = load_task(args.stage)
    runs: dict = {name: [] for name in PINS}
    for _ in range(args.rounds):
        for name, env in PINS.items():
            proc = subprocess.run([sys.executable, "-c", CHILD, args.stage, args.algo, ",".join(map(str, args.ks)),
                                   str(args.updates)], env={**os.environ, **env}, capture_output=True, text=True,
                                  cwd=ROOT, timeout=1800)
            if proc.returncode != 0:
                raise SystemExit(f"bench_update: the {name} child failed:\n{proc.stderr[-2000:]}")
            runs[name].append(json.loads(proc.stdout.strip().splitlines()[-1]))
    flops = update_flops(task)
    result = {"stage": args.stage, "algo": args.algo, "updates": args.updates, "rounds": args.rounds,
              "flop_per_update": flops, "cpu": platform.processor() or platform.machine(), "pins": {}}
    print(f"one update of one {args.stage} {args.algo} network at batch 64: {flops / 1e6:.2f} MFLOP")
    for name, rs in runs.items():
        gflops = statistics.median(r["gemm_gflops"] for r in rs)
        per = {k: statistics.median(r["per_network_us"][str(k)] for r in rs) for k in args.ks}
        floor = flops / (gflops * 1e9) * 1e6
        result["pins"][name] = {"capability": rs[0]["capability"], "gemm_gflops": gflops, "floor_us": floor,
                                "per_network_us": per}
        print(f"{name:26s} ({rs[0]['capability']}): GEMM {gflops:.0f} GFLOP/s, floor {floor:.0f} us; per network "
              + ", ".join(f"K={k}: {v:.0f} us ({v / floor:.1f}x floor)" for k, v in per.items()))
    base = result["pins"]["avx2 (pinned)"]["per_network_us"]
    for name in PINS:
        if name != "avx2 (pinned)":
            ratio = {k: result["pins"][name]["per_network_us"][k] / base[k] for k in args.ks}
            result["pins"][name]["ratio_to_pinned"] = ratio
            print(f"{name} / pinned: " + ", ".join(f"K={k}: {v:.2f}" for k, v in ratio.items()))
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(result, indent=2) + "\n")
    print(f"written {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
