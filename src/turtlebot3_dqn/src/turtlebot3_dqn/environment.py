"""Reference import path: `from turtlebot3_dqn.environment import Env` (the episode engine over ROS)."""
from turtlebot3_dqn.envs.ros_backend import Env, RosBackend, SimulatorConflict, SimulatorTimeout

__all__ = ["Env", "RosBackend", "SimulatorConflict", "SimulatorTimeout"]
