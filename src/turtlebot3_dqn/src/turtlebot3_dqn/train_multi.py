"""Entry point `python -m turtlebot3_dqn.train_multi`: K seeds trained in one process.

The code is in `turtlebot3_dqn.learning.multi_seed`."""
import sys

from turtlebot3_dqn.learning.multi_seed import main

if __name__ == "__main__":
    sys.exit(main())
