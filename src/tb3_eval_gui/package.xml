<?xml version="1.0"?>
<package format="2">
  <name>tb3_eval_gui</name>
  <version>0.1.0</version>
  <description>Evaluation of tb3_drl.py run folders: metrics, statistics, a Qt comparison window and a headless report.</description>
  <maintainer email="tb3@example.invalid">tb3 workspace</maintainer>
  <license>Apache-2.0</license>
  <buildtool_depend>catkin</buildtool_depend>

</package>
