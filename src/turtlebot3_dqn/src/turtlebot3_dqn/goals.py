"""Entry point `python -m turtlebot3_dqn.goals`: a goals file written with a reference sampler.

The code is in `turtlebot3_dqn.tasks.goals`."""
import sys

from turtlebot3_dqn.tasks.goals import main

if __name__ == "__main__":
    sys.exit(main())
