"""Entry point `python -m turtlebot3_dqn.evaluate`: a model driven to a goals file in this process, no ROS.

The code is in `turtlebot3_dqn.runs.inprocess_run`."""
import sys

from turtlebot3_dqn.guard import ctrl_c_exits_130

with ctrl_c_exits_130("evaluate", __name__):  # Ctrl-C during torch's import: one line, exit 130
    from turtlebot3_dqn.runs.inprocess_run import main

if __name__ == "__main__":
    with ctrl_c_exits_130("evaluate", __name__):
        sys.exit(main())
