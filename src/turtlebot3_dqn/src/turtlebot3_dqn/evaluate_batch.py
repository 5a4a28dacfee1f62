"""Entry point `python -m turtlebot3_dqn.evaluate_batch`: several models driven to a goals file together, no ROS.

The code is in `turtlebot3_dqn.runs.batch_eval`."""
import sys

from turtlebot3_dqn.runs.batch_eval import main

if __name__ == "__main__":
    sys.exit(main())
