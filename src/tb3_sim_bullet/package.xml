<?xml version="1.0"?>
<package format="2">
  <name>tb3_sim_bullet</name>
  <version>0.1.0</version>
  <description>A PyBullet stand-in for Gazebo: the four TurtleBot3 machine-learning stages behind Gazebo's ROS interface.</description>
  <maintainer email="tb3@example.invalid">tb3 workspace</maintainer>
  <license>Apache-2.0</license>
  <buildtool_depend>catkin</buildtool_depend>
  <exec_depend>rospy</exec_depend>
  <exec_depend>gazebo_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>tf2_msgs</exec_depend>
  <exec_depend>std_srvs</exec_depend>
  <exec_depend>visualization_msgs</exec_depend>
  <exec_depend>robot_state_publisher</exec_depend>
  <exec_depend>rviz</exec_depend>
</package>
