"""Placeholder: see the vectorised simulator."""
from turtlebot3_dqn.envs.inprocess import make_env  # noqa: F401
