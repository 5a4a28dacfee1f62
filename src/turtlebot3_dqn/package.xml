<?xml version="1.0"?>
<package format="2">
  <name>turtlebot3_dqn</name>
  <version>0.1.0</version>
  <description>Python 3 / PyTorch port of ROBOTIS turtlebot3_dqn: stage environments, goal respawn, obstacle movers, D2QN/D3QN agents, training, graphs and tb3_drl.py inference.</description>
  <maintainer email="tb3@example.invalid">tb3 workspace</maintainer>
  <license>Apache-2.0</license>
  <buildtool_depend>catkin</buildtool_depend>
  <exec_depend>rospy</exec_depend>
  <exec_depend>gazebo_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>std_srvs</exec_depend>
  <exec_depend>tb3_sim_bullet</exec_depend>
</package>
