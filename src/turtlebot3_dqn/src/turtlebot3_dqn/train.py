"""Train a DQN agent on a task preset with the in-process simulator (no ROS master needed).

    python -m turtlebot3_dqn.train --preset stage_1 --algo d3qn --seed 0 --episodes 3000 --save-dir runs/d3qn_s1
    python -m turtlebot3_dqn.train --stage 1 ...            (the same: --stage N is --preset stage_N)
    python -m turtlebot3_dqn.train --preset seed001_adam --set learning.discount=0.9 --save-dir runs/x
    python -m turtlebot3_dqn.train --preset stage_1 --resume runs/d3qn_s1/stage_1_latest.pt --save-dir runs/d3qn_s1

The environment, agent and loop are the ones the ROS nodes use (env_core, agent, train_loop); the simulator is
driven in lockstep (one 0.2 s scan period per step), which is what the ROS lockstep mode does too. The presets are
in src/turtlebot3_dqn/presets/ (`--list-presets`).
"""
from __future__ import annotations

import argparse
import shlex
import sys
from dataclasses import fields
from pathlib import Path

from turtlebot3_dqn.learning.agent import ALGORITHMS
from turtlebot3_dqn.learning.checkpoint import CheckpointError
from turtlebot3_dqn.tasks.preset import TaskError, load_task, overrides_of, preset_names
from turtlebot3_dqn.learning.train_loop import TrainConfig, TrainingFault, check_config, checkpoint_name, make_agent, train

def _defaults():
    return {f.name: (f.default, f.metadata.get("help", "")) for f in fields(TrainConfig)}


def parse_args(argv=None):
    d = _defaults()
    p = argparse.ArgumentParser(prog="python -m turtlebot3_dqn.train", description=__doc__.split("\n\n")[0])
    what = p.add_mutually_exclusive_group()
    what.add_argument("--preset", "--task", dest="preset", help=d["task"][1] + f" (default {d['task'][0]})")
    what.add_argument("--stage", type=int, choices=(1, 2, 3, 4), help="reference stage N: the same as --preset stage_N")
    p.add_argument("--set", dest="overrides", action="append", default=[], metavar="FIELD=VALUE",
                   help="override a preset field, e.g. learning.optimizer.lr=0.001 (repeatable; the checkpoint "
                        "records the result)")
    p.add_argument("--algo", "--algorithm", dest="algorithm", default=d["algorithm"][0], choices=ALGORITHMS,
                   help=d["algorithm"][1])
    for name in ("seed", "episodes"):
        p.add_argument("--" + name, type=int, default=d[name][0], help=f"{d[name][1]} (default {d[name][0]})")
    p.add_argument("--save-dir", help=d["save_dir"][1] + " (required)")
    p.add_argument("--save-every", type=int, default=d["save_every"][0], help=d["save_every"][1])
    p.add_argument("--resume", help=d["resume"][1])
    p.add_argument("--stop-at-success", type=float, metavar="RATE", help=d["stop_at_success"][1])
    p.add_argument("--success-window", type=int, default=d["success_window"][0], help=d["success_window"][1])
    p.add_argument("--plateau", type=int, metavar="N", help=d["plateau"][1])
    p.add_argument("--overwrite", action="store_true", help=d["overwrite"][1])
    p.add_argument("--noise-seeding", choices=("per_reset", "fixed"), default="per_reset",
                   help="per_reset (default): episode k sees the lidar noise of (seed, k); fixed: every episode the "
                        "same noise (how the stage 1, 2 and 4 models were trained)")
    p.add_argument("--world", default="",
                   help="world name, variant or .yaml path instead of the task's own (e.g. stage_3:kinematic)")
    p.add_argument("--extra-terminal-rows", action="store_true",
                   help="reproduce the reference's extra s'->[r]*5 training rows (= --set "
                        "learning.extra_terminal_rows=true)")
    p.add_argument("--no-tensorboard", dest="tensorboard", action="store_false",
                   help="no TensorBoard event files (default: written beside training.csv; "
                        "tensorboard --logdir SAVE_DIR shows them)")
    p.add_argument("--fast", action="store_true", help=d["fast"][1])
    p.add_argument("--list-presets", action="store_true", help="print the preset names and exit")
    p.add_argument("--quiet", action="store_true", help="no progress line per episode")
    args = p.parse_args(argv)
    if not args.save_dir and not args.list_presets:
        p.error("the following arguments are required: --save-dir")
    return args


def main(argv=None) -> int:
    args = parse_args(argv)
    if args.list_presets:
        for name in preset_names():
            print(f"{name:28s} {load_task(name).description}")
        return 0
    command = "python -m turtlebot3_dqn.train " + shlex.join(sys.argv[1:] if argv is None else list(argv))
    preset = args.preset or (f"stage_{args.stage}" if args.stage else TrainConfig.task)
    try:
        task = load_task(preset, overrides_of(args.overrides, args.extra_terminal_rows))
    except TaskError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    cfg = TrainConfig(task=task, algorithm=args.algorithm, episodes=args.episodes, seed=args.seed,
                      save_dir=args.save_dir, save_every=args.save_every, resume=args.resume,
                      stop_at_success=args.stop_at_success, success_window=args.success_window,
                      plateau=args.plateau, command=command, overwrite=args.overwrite, tensorboard=args.tensorboard,
                      fast=args.fast)
    try:
        check_config(cfg)
        agent, first = make_agent(cfg)
        check_config(cfg, first)
    except (CheckpointError, ValueError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    from turtlebot3_dqn.envs.inprocess import make_env  # imports pybullet; after argument checks
    env = make_env(task, seed=args.seed, noise_seeding=args.noise_seeding, world=args.world or None)
    log = (lambda msg: None) if args.quiet else (lambda msg: print(msg, flush=True))
    try:
        result = train(env, agent, cfg, first, log=log)
    except CheckpointError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except TrainingFault as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 1
    finally:
        env.backend.close()
    print(f"{result.stopped}: episodes {result.first_episode}..{result.last_episode}, {result.env_steps} steps in "
          f"{result.wall_seconds:.1f} s ({result.env_steps / max(result.wall_seconds, 1e-9):.0f} steps/s); "
          f"log {result.csv_path}", flush=True)
    if result.signum:
        print(f"stopped by {'SIGINT' if result.signum == 2 else 'SIGTERM'} after episode {result.last_episode}; "
              f"resume with --resume {checkpoint_name(cfg.save_dir, task, 'latest')}.pt", file=sys.stderr)
    return result.exit_code


if __name__ == "__main__":
    sys.exit(main())
