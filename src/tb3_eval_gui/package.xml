<?xml version="1.0"?>
<package format="2">
  <name>tb3_eval_gui</name>
  <version>0.1.0</version>
  <description>Evaluation of tb3_drl.py run folders: metrics, statistics, a Qt comparison window and a headless report.</description>
  <maintainer email="tb3@example.invalid">tb3 workspace</maintainer>
  <license>Apache-2.0</license>
  <buildtool_depend>catkin</buildtool_depend>
  <!-- No ROS at run time: Python, the run folders and these libraries (pinned in requirements.txt). -->
  <!-- turtlebot3_dqn: only its pure module runs.format (the run-folder format; no rospy, no torch).
       tb3_sim_bullet: robot, free_space and transforms (no ROS, no PyBullet). -->
  <exec_depend>tb3_sim_bullet</exec_depend>
  <exec_depend>turtlebot3_dqn</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-pyqt5</exec_depend>
  <exec_depend>python3-pyqtgraph</exec_depend>
  <!-- rosbags (bag_import: ROS 1 bags read without ROS) has no rosdep key: it is PyPI-only, pinned in
       requirements.txt. -->
</package>
