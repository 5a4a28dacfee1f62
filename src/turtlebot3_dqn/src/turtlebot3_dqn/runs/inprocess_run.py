"""In-process evaluation: tb3_drl.py's goal run over the simulator core in this process (no ROS).

    python -m turtlebot3_dqn.evaluate --model save_model/stage_1_d3qn.pt --out runs/s1 [--goals goals.txt]

It writes the same run folder as `rosrun turtlebot3_dqn tb3_drl.py` in lockstep (tests compare the two); use it
for quick checks while training. Published figures come from tb3_drl.py. The options are tb3_drl.py's
(options.RunOptions), as flags.
"""
from __future__ import annotations

import argparse
import sys

from tb3_sim_bullet.errors import RobotError, SimError, WorldError
from turtlebot3_dqn.envs.inprocess import InProcessBackend
from turtlebot3_dqn.runs.goal_runner import GoalRunner, tracked_positions
from turtlebot3_dqn.runs.options import OptionError, RunOptions
from turtlebot3_dqn.runs.prepare import RunSetupError, arena_warnings, goal_env, prepare_run, run_guarded
from turtlebot3_dqn.tasks.state import yaw_from_quaternion


def in_process_obstacles(sim, tracked):
    def pose(name):
        p, _twist = sim.get_model_state(name)
        return p[0], p[1], yaw_from_quaternion(*p[3:7])
    return lambda _robot_pose, _t: tracked_positions(tracked, pose)


def run(opts, seed: int = 0, log=print, command: str = "") -> int:
    """The run (`opts`: RunOptions or a dict of them); returns the exit code (0 done, 130 / 143 stopped by SIGINT /
    SIGTERM); RunSetupError otherwise, with nothing written (the simulator is built before the run folder, so a world
    it cannot load, e.g. an obstacle on the spawn pose, leaves no folder behind)."""
    if seed < 0:
        raise RunSetupError(f"--seed {seed} must be >= 0 (it seeds the simulator's lidar noise)")
    try:
        opts = opts if isinstance(opts, RunOptions) else RunOptions.from_mapping(opts)
    except OptionError as e:
        raise RunSetupError(str(e)) from None
    backend = None

    def make_backend(task, run_meta):
        nonlocal backend
        try:
            backend = InProcessBackend(task.world, seed=seed, lidar_beams=task.lidar.beams, robot=task.robot,
                                       noise_seeding=run_meta["settings"].get("noise_seeding", "fixed"))
        except (SimError, WorldError, RobotError) as e:
            raise RunSetupError(f"world {task.world}: {e}") from None

    try:
        # noise_seeding is recorded (and used) for wander runs only: their episodes all start at the spawn pose
        prep = prepare_run(opts, {"mode": "in-process", "lockstep": True, "real_time_factor": 0.0, "seed": seed,
                                  "noise_seeding": "per_reset"}, command, before_folder=make_backend,
                           overwrite_flag="--overwrite")
        assert backend is not None  # made by make_backend, which prepare_run calls before it opens the folder

        def body(intr):
            for w in arena_warnings(prep.goals, prep.world):
                log("warning: " + w)
            runner = GoalRunner(goal_env(prep, backend, backend.range_min), prep.agent.greedy_action,
                                in_process_obstacles(backend.sim, prep.tracked), prep.folder,
                                reset_each_episode=opts.reset_each_episode, log=log, deferred=intr.deferred)
            runner.run(prep.goals)
            return 0
        return run_guarded(prep, "evaluate", log, body)
    finally:
        if backend is not None:
            backend.close()


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    for name, typ, default, help_ in RunOptions.specs(ros=False):
        flag = "--" + name.replace("_", "-")
        if typ is bool:
            ap.add_argument(flag, action="store_true", help=help_)
        else:
            ap.add_argument(flag, type=typ, default=default, required=name in ("model", "out"),
                            help=f"{help_} (default {default!r})")
    ap.add_argument("--seed", type=int, default=0, help="seed of the simulator's lidar noise")
    ap.add_argument("--quiet", action="store_true", help="print only the summary")
    a = ap.parse_args(argv)
    values = {name: getattr(a, name) for name, *_ in RunOptions.specs(ros=False)}
    log = ((lambda m: print(m, flush=True) if m.startswith(("summary", "warning", "evaluate")) else None) if a.quiet
           else (lambda m: print(m, flush=True)))
    try:
        opts = RunOptions.from_mapping(values, where=lambda n: "--" + n.replace("_", "-"))
        return run(opts, a.seed, log,
                   "python -m turtlebot3_dqn.evaluate " + " ".join(sys.argv[1:] if argv is None else argv))
    except (RunSetupError, OptionError) as e:
        print(f"evaluate: {e}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
