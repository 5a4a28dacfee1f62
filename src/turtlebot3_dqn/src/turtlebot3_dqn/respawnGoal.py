"""Reference import path: `from turtlebot3_dqn.respawnGoal import Respawn` (the goal marker over ROS)."""
from turtlebot3_dqn.envs.goal_marker import GOAL_NAME, Respawn, RespawnError

__all__ = ["GOAL_NAME", "Respawn", "RespawnError"]
