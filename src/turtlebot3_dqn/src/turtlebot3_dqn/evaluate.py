"""Entry point `python -m turtlebot3_dqn.evaluate`: a model driven to a goals file in this process, no ROS.

The code is in `turtlebot3_dqn.runs.inprocess_run`."""
import sys

from turtlebot3_dqn.runs.inprocess_run import main

if __name__ == "__main__":
    sys.exit(main())
