<?xml version="1.0"?>
<package format="2">
  <name>tb3_studies</name>
  <version>0.1.0</version>
  <description>Studies over the turtlebot3_dqn port: sweeps (grids of trials on Ray or local processes), trials (train, choose a checkpoint, test), the papers' experiments and their reports. No ROS master needed.</description>
  <maintainer email="tb3@example.invalid">tb3 workspace</maintainer>
  <license>Apache-2.0</license>
  <buildtool_depend>catkin</buildtool_depend>
  <exec_depend>turtlebot3_dqn</exec_depend>
  <exec_depend>tb3_eval_gui</exec_depend>
  <exec_depend>tb3_sim_bullet</exec_depend>
</package>
