"""Reference import path: `from turtlebot3_dqn.environment_stage_1 import Env` (the ROS `Env` on preset stage_1).

The stage differences live in the task presets (presets/stage_1.yaml), not in code."""
from turtlebot3_dqn.envs.ros_backend import stage_env_class

Env = stage_env_class("stage_1")
