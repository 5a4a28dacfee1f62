<?xml version="1.0"?>
<package format="2">
  <name>gazebo_msgs</name>
  <version>2.9.2</version>
  <description>The subset of Gazebo's gazebo_msgs (gazebo_ros_pkgs, noetic-devel) that tb3_sim_bullet speaks: same names and fields, hence the same md5sums.</description>
  <maintainer email="tb3@example.invalid">tb3 workspace</maintainer>
  <license>BSD</license>
  <buildtool_depend>catkin</buildtool_depend>
  <build_depend>message_generation</build_depend>
  <depend>geometry_msgs</depend>
  <depend>std_msgs</depend>
  <exec_depend>message_runtime</exec_depend>
</package>
