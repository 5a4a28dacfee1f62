"""Entry point `python -m turtlebot3_dqn.train_multi`: K seeds trained in one process.

The code is in `turtlebot3_dqn.learning.multi_seed`."""
import sys

from turtlebot3_dqn.guard import ctrl_c_exits_130

with ctrl_c_exits_130("train_multi", __name__):  # Ctrl-C during torch's import: one line, exit 130
    from turtlebot3_dqn.learning.multi_seed import main

if __name__ == "__main__":
    with ctrl_c_exits_130("train_multi", __name__):
        sys.exit(main())
