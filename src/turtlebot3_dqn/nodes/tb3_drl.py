#!/usr/bin/env python3
"""tb3_drl.py: drive a trained model to every goal of a goals file and write a run folder (as in [DQN-eval]).

    rosrun turtlebot3_dqn tb3_drl.py _model:=MODEL.pt _out:=runs/d3qn [_goals:=goals.txt] [_stage:=3]
    rosrun turtlebot3_dqn tb3_drl.py --model MODEL.pt --out runs/d3qn      (the same as flags)

Private params / flags (turtlebot3_dqn.options.RunOptions; `--help` lists them): model, out, goals (default: the
task's test goals), preset or stage (default: the task the model was trained on), max_steps (0: the task's step
limit), reset_each_episode, bag (true writes <out>/run.bag, a string is a path), overwrite, label, timeout (s to
wait for the simulator, 30), allow_world_mismatch (false: refuse a run whose task's world is not the one the
simulator announces).
Topics: /tb3_drl/goal (geometry_msgs/PointStamped, frame_id "episode <n>"), /tb3_drl/result (std_msgs/String,
one JSON line per finished episode), /tb3_drl/run_info (std_msgs/String, latched: run.json).
"""
import sys

from turtlebot3_dqn.guard import ctrl_c_exits_130

with ctrl_c_exits_130("tb3_drl.py", __name__):  # Ctrl-C during rospy's and torch's imports: one line, exit 130
    import argparse

    import rospy

    from tb3_sim_bullet.private_params import private_names, unknown_params_message
    from turtlebot3_dqn.ros.master import END_LAUNCH_PARAM, end_parent_launch, require_master, running_node
    from turtlebot3_dqn.runs.options import RunOptions
    from turtlebot3_dqn.runs.prepare import RunSetupError

# the private params this node reads: the options, and ~end_launch (read by end_parent_launch when the run is over)
KNOWN_PARAMS = tuple(name for name, *_ in RunOptions.specs()) + (END_LAUNCH_PARAM,)


def parse_args(argv):
    ap = argparse.ArgumentParser(prog="tb3_drl.py", description=__doc__.split("\n")[0])
    for name, _typ, default, help_ in RunOptions.specs():
        ap.add_argument("--" + name, "--" + name.replace("_", "-"), dest=name, type=str, default=None,
                        help=f"{help_} (default {default!r})")
    return ap.parse_args(argv)


def read_options(args, get_param, has_param, delete_param, given=()) -> RunOptions:
    """Flags first, else private params; every private param of this node is deleted from the parameter server
    before any is checked (a bad one must not stay behind and poison the next run on the same master). `given`: the
    names of the node's private params on the server; one it does not know (KNOWN_PARAMS) is a ValueError naming it
    and the nearest known name (`_max_step:=` -> `_max_steps:=`)."""
    raw, where = {}, {}
    for name, *_ in RunOptions.specs():
        if has_param("~" + name):
            raw[name], where[name] = get_param("~" + name), f"_{name}:="
            delete_param("~" + name)
    unknown = unknown_params_message(given, KNOWN_PARAMS)
    if unknown:
        for name in given:
            if name not in KNOWN_PARAMS:
                delete_param("~" + name)
        raise ValueError(unknown)
    for name, *_ in RunOptions.specs():
        flag = getattr(args, name)
        if flag is not None:
            raw[name], where[name] = flag, f"--{name}"
    return RunOptions.from_mapping(raw, where=lambda n: where.get(n, n))


def main():
    args = parse_args(rospy.myargv(sys.argv)[1:])
    require_master("tb3_drl.py")
    name = rospy.names.resolve_name(rospy.names.get_mappings().get("__name", "tb3_drl"))
    other = running_node(name if name.startswith("/") else "/" + name)
    if other:  # a second node of the same name would shut the first one down in the middle of its run
        print(f"tb3_drl.py: a node {name} ({other}) already runs on this master; two runs would share the "
              f"simulator. Wait for it to finish (or stop it) and run this again", file=sys.stderr, flush=True)
        return 2
    try:
        rospy.init_node("tb3_drl", disable_signals=True)
    except rospy.exceptions.ROSException as e:
        print(f"tb3_drl.py: {e}", file=sys.stderr, flush=True)
        return 2
    try:
        opts = read_options(args, rospy.get_param, rospy.has_param, rospy.delete_param,
                            private_names(rospy.get_param_names(), rospy.get_name()))
    except ValueError as e:
        print(f"tb3_drl.py: {e}", file=sys.stderr, flush=True)
        return 2
    from turtlebot3_dqn.ros.drl_node import run_on_ros  # here, not at the top: torch; after the option checks
    try:
        return run_on_ros(opts, log=lambda m: print(m, flush=True), command=" ".join(sys.argv))
    except RunSetupError as e:
        print(f"tb3_drl.py: {e}", file=sys.stderr, flush=True)
        return 2
    except KeyboardInterrupt:  # before the run loop took over the signals
        print("tb3_drl.py: interrupted before the first episode", file=sys.stderr, flush=True)
        return 130


def _main_then_end_launch():
    try:
        return main()
    finally:
        end_parent_launch()  # the infer launch files ask for it: the run is over, so is the launch


if __name__ == "__main__":
    with ctrl_c_exits_130("tb3_drl.py", __name__):
        sys.exit(_main_then_end_launch())
