"""Entry point `python -m turtlebot3_dqn.curves`: a training.csv drawn to a PNG.

The code is in `turtlebot3_dqn.learning.curves`."""
import sys

from turtlebot3_dqn.learning.curves import main

if __name__ == "__main__":
    sys.exit(main())
