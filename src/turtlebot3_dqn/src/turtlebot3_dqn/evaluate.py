"""In-process evaluation: tb3_drl.py's goal run over the simulator core in this process (no ROS).

    python -m turtlebot3_dqn.evaluate --model save_model/stage_1_d3qn.pt --out runs/s1 [--goals goals.txt]

It writes the same run folder as `rosrun turtlebot3_dqn tb3_drl.py` in lockstep (tests compare the two); use it
for quick checks while training. Published figures come from tb3_drl.py.
"""
from __future__ import annotations

import argparse
import sys

from .drl_run import RunSetupError, arena_warnings, prepare_run, run_guarded
from .inference import GoalRunner, StageObserver, tracked_positions
from .inprocess import InProcessBackend
from .stages import get_stage
from .state_reward import yaw_from_quaternion


def in_process_obstacles(sim, tracked):
    def pose(name):
        p, _twist = sim.get_model_state(name)
        return p[0], p[1], yaw_from_quaternion(*p[3:7])
    return lambda _robot_pose, _t: tracked_positions(tracked, pose)


def run(opts: dict, seed: int = 0, log=print, command: str = "") -> int:
    """The run; returns the exit code (0 done, 130 / 143 stopped by SIGINT / SIGTERM); RunSetupError otherwise."""
    settings = {"mode": "in-process", "lockstep": True, "real_time_factor": 0.0, "seed": seed, "lidar_beams": 24}
    prep = prepare_run(opts, settings, command)
    backend = None

    def body(intr):
        nonlocal backend
        for w in arena_warnings(prep.goals, prep.world):
            log("warning: " + w)
        backend = InProcessBackend(get_stage(prep.stage).world, seed=seed)
        runner = GoalRunner(backend, StageObserver(prep.stage, backend.range_min), prep.agent.greedy_action,
                            in_process_obstacles(backend.sim, prep.tracked), prep.folder,
                            max_steps=int(opts.get("max_steps", 500)),
                            reset_each_episode=bool(opts.get("reset_each_episode")), log=log,
                            deferred=intr.deferred)
        runner.run(prep.goals)
        return 0
    try:
        return run_guarded(prep, "evaluate", log, body)
    finally:
        if backend is not None:
            backend.close()


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--model", required=True)
    ap.add_argument("--out", required=True)
    ap.add_argument("--goals", default="")
    ap.add_argument("--stage", type=int, default=0)
    ap.add_argument("--max-steps", type=int, default=500)
    ap.add_argument("--reset-each-episode", action="store_true")
    ap.add_argument("--overwrite", action="store_true")
    ap.add_argument("--label", default="")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--quiet", action="store_true", help="print only the summary")
    a = ap.parse_args(argv)
    opts = {k: getattr(a, k) for k in ("model", "out", "goals", "stage", "max_steps", "reset_each_episode",
                                        "overwrite", "label")}
    log = (lambda m: print(m, flush=True) if m.startswith(("summary", "warning", "evaluate")) else None) if a.quiet else \
        (lambda m: print(m, flush=True))
    try:
        return run(opts, a.seed, log,
                   "python -m turtlebot3_dqn.evaluate " + " ".join(sys.argv[1:] if argv is None else argv))
    except RunSetupError as e:
        print(f"evaluate: {e}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
