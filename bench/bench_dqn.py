"""Benchmark of turtlebot3_dqn training (not a test): figures printed and written to bench/results/dqn.json.

    source devel/setup.bash && .venv/bin/python bench/bench_dqn.py [--steps 3000] [--no-ros]

1. in-process training throughput: env steps per wall second *including* the action choice, replay append and the
   minibatch update (stage 1 and 3, d3qn, lockstep: 0.2 s sim per step), after the replay holds 64 transitions;
2. the same through ROS: a real master, the `gazebo_sim` node in lockstep and `environment.Env` (skipped with
   --no-ros, or reported as skipped if the node is not built);
3. the batched minibatch update vs the reference's per-sample loop on the same minibatches (target >= 20x): both the
   target construction alone and the whole update (targets + the fit, which both versions share).
"""
from __future__ import annotations

import argparse
import json
import os
import platform
import sys
import time
from pathlib import Path

import numpy as np
import torch

torch.set_num_threads(1)

from turtlebot3_dqn.learning.agent import Agent, reference_targets, training_batch  # noqa: E402
from turtlebot3_dqn.tasks.preset import load_task  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]


def training_throughput(env, agent, steps: int) -> dict:
    """Env steps per wall second of the training loop body (act, step, remember, train_step)."""
    state = env.reset()
    t_env = t_total = 0.0
    counted = episodes = 0
    while counted < steps:
        t0 = time.perf_counter()
        action = agent.act(state)
        t1 = time.perf_counter()
        next_state, reward, done = env.step(action)
        t2 = time.perf_counter()
        agent.remember(state, action, reward, next_state, done)
        trained = agent.train_step() is not None
        t3 = time.perf_counter()
        if trained:
            counted += 1
            t_env += t2 - t1
            t_total += t3 - t0
        state = next_state
        if env.ended:  # a collision, or the task's step limit (a goal respawns and the episode goes on)
            agent.end_episode()
            state = env.reset()
            episodes += 1
        else:
            agent.global_step += 1
    return {"steps": counted, "steps_per_s": counted / t_total, "env_only_steps_per_s": counted / t_env,
            "update_share": 1 - t_env / t_total, "episodes": episodes}


def bench_inprocess(stage: int, steps: int) -> dict:
    from turtlebot3_dqn.envs.inprocess import make_env
    env = make_env(load_task(f"stage_{stage}"), seed=0)
    agent = Agent(load_task(f"stage_{stage}"), algorithm="d3qn", seed=0)
    try:
        return training_throughput(env, agent, steps)
    finally:
        env.backend.close()


def bench_ros(stage: int, steps: int) -> dict:
    from tb3_sim_bullet.harness import RosMaster, node_output, start_simulator, stop_process
    master = RosMaster().start()
    proc = None
    try:
        proc = start_simulator(master, stage, use_sim_time=True, log_name="bench_gazebo")
        for k, v in master.env.items():
            if k.startswith("ROS_"):
                os.environ[k] = v
        import rospy
        from turtlebot3_dqn.envs.ros_backend import Env
        rospy.init_node("bench_dqn", disable_signals=True)
        env = Env(task=load_task(f"stage_{stage}"), seed=0, scan_timeout=30)
        agent = Agent(load_task(f"stage_{stage}"), algorithm="d3qn", seed=0)
        result = training_throughput(env, agent, steps)
        rospy.signal_shutdown("bench done")
        return result
    except Exception as exc:
        tail = node_output(proc)[-1500:] if proc is not None else ""
        return {"skipped": f"{type(exc).__name__}: {exc}", "node_output": tail}
    finally:
        if proc is not None:
            stop_process(proc)
        master.stop()


def bench_update_ratio(algorithm: str, repeats: int) -> dict:
    """Per update, seconds: batched targets / reference loop targets, and whole updates (targets + one fit)."""
    agent = Agent(load_task("stage_2"), algorithm=algorithm, seed=0)
    size = agent.state_size  # 28
    rng = np.random.default_rng(0)
    for _ in range(5000):
        agent.remember(rng.uniform(0, 3.5, size), int(rng.integers(5)), float(rng.normal(0, 20)),
                       rng.uniform(0, 3.5, size), bool(rng.random() < 0.05))
    agent.target.load_state_dict(agent.online.state_dict())
    batches = [agent.memory.sample(64, rng) for _ in range(repeats)]

    def predictor(net):
        def predict(s):
            with torch.no_grad():
                return net(torch.as_tensor(np.asarray(s, np.float32)).unsqueeze(0))[0].numpy()
        return predict

    def fit(x, y):
        agent.online.train()
        loss = torch.mean((agent.online(x) - y) ** 2)
        agent.optimizer.zero_grad(set_to_none=True)
        loss.backward()
        agent.optimizer.step()

    def batched(b, with_fit):
        x, y = training_batch(agent.online, agent.target, b, algorithm, 0.99)
        if with_fit:
            fit(x, y)

    def per_sample(b, with_fit):
        agent.online.eval()
        xr, yr = reference_targets(predictor(agent.online), predictor(agent.target), b, algorithm, 0.99,
                                   extra_terminal_rows=False)
        if with_fit:
            fit(torch.as_tensor(xr, dtype=torch.float32), torch.as_tensor(yr, dtype=torch.float32))

    out = {}
    for with_fit in (False, True):
        times = {}
        for name, fn in (("batched", batched), ("per_sample", per_sample)):
            fn(batches[0], with_fit)  # warm up
            t0 = time.perf_counter()
            for b in batches:
                fn(b, with_fit)
            times[name] = (time.perf_counter() - t0) / len(batches)
        key = "update" if with_fit else "targets"
        out[key] = {"batched_ms": times["batched"] * 1e3, "per_sample_ms": times["per_sample"] * 1e3,
                    "ratio": times["per_sample"] / times["batched"]}
    return out


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--steps", type=int, default=3000, help="env steps timed per throughput run")
    p.add_argument("--ros-steps", type=int, default=1000)
    p.add_argument("--repeats", type=int, default=100, help="minibatches per update-ratio measurement")
    p.add_argument("--no-ros", action="store_true")
    p.add_argument("--out", default=str(ROOT / "bench" / "results" / "dqn.json"))
    args = p.parse_args(argv)
    results = {"machine": {"python": platform.python_version(), "torch": torch.__version__,
                           "cpus": os.cpu_count(), "torch_threads": torch.get_num_threads()},
               "command": " ".join([sys.executable, *sys.argv])}
    for stage in (1, 3):
        r = bench_inprocess(stage, args.steps)
        results[f"inprocess_stage_{stage}"] = r
        print(f"in-process stage {stage} d3qn: {r['steps_per_s']:.0f} env steps/s including the update "
              f"(env alone {r['env_only_steps_per_s']:.0f}/s, update share {r['update_share']:.0%})", flush=True)
    if not args.no_ros:
        r = bench_ros(1, args.ros_steps)
        results["ros_lockstep_stage_1"] = r
        if "skipped" in r:
            print(f"ROS lockstep: skipped ({r['skipped']})", flush=True)
        else:
            print(f"ROS lockstep stage 1 d3qn: {r['steps_per_s']:.0f} env steps/s including the update "
                  f"(env alone {r['env_only_steps_per_s']:.0f}/s)", flush=True)
    for algorithm in ("dqn", "d3qn"):
        r = bench_update_ratio(algorithm, args.repeats)
        results[f"update_ratio_{algorithm}"] = r
        print(f"{algorithm} minibatch of 64: targets batched {r['targets']['batched_ms']:.2f} ms vs per-sample "
              f"{r['targets']['per_sample_ms']:.2f} ms = {r['targets']['ratio']:.1f}x; whole update (+fit) "
              f"{r['update']['batched_ms']:.2f} vs {r['update']['per_sample_ms']:.2f} ms = "
              f"{r['update']['ratio']:.1f}x", flush=True)
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(results, indent=2) + "\n")
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
