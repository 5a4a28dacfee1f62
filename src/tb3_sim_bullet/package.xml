<?xml version="1.0"?>
<package format="2">
  <name>tb3_sim_bullet</name>
  <version>0.1.0</version>
  <description>A PyBullet stand-in for Gazebo: the four TurtleBot3 machine-learning stages behind Gazebo's ROS interface.</description>
  <maintainer email="tb3@example.invalid">tb3 workspace</maintainer>
  <license>Apache-2.0</license>
  <buildtool_depend>catkin</buildtool_depend>
  <!-- ROS: the simulator node (ros_bridge, ros_extras) and paths in an install space (rospkg); the core (simulator,
       world, robot, lidar) imports none of it. -->
  <exec_depend>rospy</exec_depend>
  <exec_depend>rosgraph</exec_depend>
  <exec_depend>python3-rospkg</exec_depend>
  <exec_depend>gazebo_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>tf2_msgs</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>std_srvs</exec_depend>
  <exec_depend>visualization_msgs</exec_depend>
  <!-- started by the launch files -->
  <exec_depend>robot_state_publisher</exec_depend>
  <exec_depend>rviz</exec_depend>
  <!-- Python libraries: numpy, scipy (free_space), yaml (the world and robot files). -->
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <!-- pybullet (simulator, lidar, bodies, contact) has no rosdep key: it is PyPI-only, pinned in requirements.txt. -->
</package>
