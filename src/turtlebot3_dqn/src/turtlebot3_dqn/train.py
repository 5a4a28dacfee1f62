"""Train a DQN / D2QN / D3QN agent on a stage with the in-process simulator (no ROS master needed).

    python -m turtlebot3_dqn.train --stage 1 --algo d3qn --seed 0 --episodes 3000 --save-dir runs/d3qn_s1
    python -m turtlebot3_dqn.train --stage 1 --algo d3qn --resume runs/d3qn_s1/stage_1_latest.pt --save-dir runs/d3qn_s1

The environment, agent and loop are the ones the ROS nodes use (env_core, agent, train_loop); the simulator is
driven in lockstep (one 0.2 s scan period per step), which is what the ROS lockstep mode does too.
"""
from __future__ import annotations

import argparse
import shlex
import sys
from pathlib import Path

from .agent import ALGORITHMS, AgentConfig
from .checkpoint import CheckpointError
from .stages import STAGES
from .train_loop import TrainConfig, TrainingFault, check_config, make_agent, train


def parse_args(argv=None):
    p = argparse.ArgumentParser(prog="python -m turtlebot3_dqn.train", description=__doc__.split("\n\n")[0])
    p.add_argument("--stage", type=int, required=True, choices=sorted(STAGES))
    p.add_argument("--algo", "--algorithm", dest="algo", default="d3qn", choices=ALGORITHMS)
    p.add_argument("--seed", type=int, default=0, help="seeds the agent, the goal sampler and the lidar noise")
    p.add_argument("--episodes", type=int, default=3000, help="number of the last episode (default 3000)")
    p.add_argument("--save-dir", required=True, help="checkpoints and training.csv go here")
    p.add_argument("--save-every", type=int, default=10, help="checkpoint every N episodes (and after the last)")
    p.add_argument("--resume", help="checkpoint (.pt/.json/stem) to continue from: weights, epsilon, episode")
    p.add_argument("--stop-at-success", type=float, metavar="RATE",
                   help="stop once goals / goal attempts over the last --success-window episodes >= RATE")
    p.add_argument("--success-window", type=int, default=100)
    p.add_argument("--plateau", type=int, metavar="N",
                   help="stop when that goal rate has not improved by 0.01 for N episodes (the success plateau)")
    p.add_argument("--overwrite", action="store_true",
                   help="replace a training already in --save-dir (deletes only its training.csv and checkpoints)")
    p.add_argument("--lidar-beams", type=int, default=24, help="must be 24: the stages' states hold 24 beams")
    p.add_argument("--noise-seeding", choices=("per_reset", "fixed"), default="per_reset",
                   help="per_reset (default): episode k sees the lidar noise of (seed, k); fixed: every episode the "
                        "same noise (how the stage 1, 2 and 4 models were trained)")
    p.add_argument("--world", default="",
                   help="world name, variant or .yaml path instead of the stage's own (e.g. stage_3:kinematic)")
    p.add_argument("--extra-terminal-rows", action="store_true",
                   help="reproduce the reference's extra s'->[r]*5 training rows for terminal samples")
    p.add_argument("--quiet", action="store_true", help="no progress line per episode")
    return p.parse_args(argv)


def main(argv=None) -> int:
    args = parse_args(argv)
    command = "python -m turtlebot3_dqn.train " + shlex.join(sys.argv[1:] if argv is None else list(argv))
    cfg = TrainConfig(stage=args.stage, algorithm=args.algo, episodes=args.episodes, seed=args.seed,
                      save_dir=args.save_dir, save_every=args.save_every, resume=args.resume,
                      stop_at_success=args.stop_at_success, success_window=args.success_window, plateau=args.plateau, command=command,
                      overwrite=args.overwrite, agent=AgentConfig(extra_terminal_rows=args.extra_terminal_rows))
    if args.lidar_beams != 24:
        print(f"error: --lidar-beams {args.lidar_beams}: the stages' states hold 24 beams (the reference LDS "
              f"sampling); other counts would not fit the network", file=sys.stderr)
        return 2
    try:
        check_config(cfg)
        agent, first = make_agent(cfg)
        check_config(cfg, first)
    except (CheckpointError, ValueError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    from .inprocess import make_env  # imports pybullet; after argument checks
    env = make_env(args.stage, seed=args.seed, lidar_beams=args.lidar_beams, noise_seeding=args.noise_seeding,
                   world=args.world or None)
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
              f"resume with --resume {Path(cfg.save_dir) / f'stage_{cfg.stage}_latest.pt'}", file=sys.stderr)
    return result.exit_code


if __name__ == "__main__":
    sys.exit(main())
