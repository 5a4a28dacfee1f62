<launch>
  <!-- Drive a trained model to every goal and write a run folder (tb3_drl.py), on stage 1.
       roslaunch launch/infer_stage_1.launch checkpoint:=$(pwd)/src/turtlebot3_dqn/save_model/stage_1_d3qn.pt out:=$(pwd)/runs/s1_d3qn
       The simulator runs in lockstep (deterministic, fast); lockstep:=false runs it in real time at real_time_factor. -->
  <arg name="checkpoint" default="" doc="the trained model to drive (.pt, or its save dir; tb3_drl.py's _model:=)"/>
  <arg name="out"/>
  <arg name="goals" default="$(find turtlebot3_dqn)/../../goals.txt"/>
  <arg name="max_steps" default="0" doc="0: the task's step limit (termination.max_steps)"/>
  <arg name="preset" default="" doc="task preset; empty: the one the model was trained on"/>
  <arg name="model" default="burger" doc="burger | waffle_pi: the robot (TurtleBot3's model:=; the task's robot, not TURTLEBOT3_MODEL). A path here is the old spelling of checkpoint:= (deprecated)"/>
  <arg name="robot" default="" doc="deprecated: the old name of model"/>
  <arg name="lidar_beams" default="24" doc="the task's lidar.beams (11 for seed001_*, 37 for seed004*)"/>
  <arg name="reset_each_episode" default="false"/>
  <arg name="bag" default="false"/>
  <arg name="overwrite" default="false"/>
  <arg name="label" default=""/>
  <arg name="seed" default="0"/>
  <arg name="lockstep" default="true" doc="true: one 0.2 s scan period per command (deterministic, fast); false: real time at real_time_factor"/>
  <arg name="real_time" default="" doc="deprecated: real_time:=true is lockstep:=false"/>
  <arg name="real_time_factor" default="1.0"/>
  <arg name="gui" default="false"/>
  <arg name="rviz" default="false" doc="true: rviz with the robot model, scan, odometry, goal and obstacles"/>
  <arg name="simulator" default="true" doc="false: use the simulator already running on this master (one /gazebo per master; a second one refuses to start)"/>
  <!-- the old spellings, still accepted with one line saying the new one: model:=PATH (now checkpoint:=), robot:= (now model:=), real_time:= (now lockstep:=) -->
  <arg name="model_is_path" value="$(eval '/' in str(model) or str(model).endswith('.pt'))"/>
  <arg name="run_checkpoint" value="$(eval model if model_is_path else checkpoint)"/>
  <arg name="run_robot" value="$(eval robot if robot != '' else 'burger' if model_is_path else model)"/>
  <arg name="run_lockstep" value="$(eval lockstep if real_time == '' else not real_time)"/>
  <arg name="real_time_as_lockstep" value="$(eval 'false' if real_time else 'true')"/>
  <node if="$(arg model_is_path)" name="deprecated_model_arg" pkg="tb3_sim_bullet" type="launch_note" output="screen" args="model:=$(arg model) is deprecated for the trained model: use checkpoint:=$(arg model) (model:= names the robot, as in the TurtleBot3 launch files)"/>
  <node if="$(eval robot != '')" name="deprecated_robot_arg" pkg="tb3_sim_bullet" type="launch_note" output="screen" args="robot:=$(arg robot) is deprecated: use model:=$(arg robot)"/>
  <node if="$(eval real_time != '')" name="deprecated_real_time_arg" pkg="tb3_sim_bullet" type="launch_note" output="screen" args="real_time:=$(arg real_time) is deprecated: use lockstep:=$(arg real_time_as_lockstep)"/>
  <node if="$(eval run_checkpoint == '')" name="no_checkpoint" pkg="tb3_sim_bullet" type="launch_note" output="screen" args="no trained model given: checkpoint:=PATH.pt"/>
  <include if="$(arg simulator)" file="$(find tb3_sim_bullet)/launch/turtlebot3_stage_1.launch">
    <arg name="lockstep" value="$(arg run_lockstep)"/>
    <arg name="real_time_factor" value="$(arg real_time_factor)"/>
    <arg name="seed" value="$(arg seed)"/>
    <arg name="lidar_beams" value="$(arg lidar_beams)"/>
    <arg name="model" value="$(arg run_robot)"/>
    <arg name="gui" value="$(arg gui)"/>
    <arg name="rviz" value="$(arg rviz)"/>
  </include>
  <!-- not required="true": a clean finish ends the launch through ~end_launch, without roslaunch's red "died" line -->
  <node pkg="turtlebot3_dqn" type="tb3_drl.py" name="tb3_drl" output="screen">
    <param name="end_launch" value="true"/>
    <param name="model" value="$(arg run_checkpoint)"/>
    <param name="out" value="$(arg out)"/>
    <param name="goals" value="$(arg goals)"/>
    <param name="preset" value="$(arg preset)"/>
    <param name="max_steps" value="$(arg max_steps)"/>
    <param name="reset_each_episode" value="$(arg reset_each_episode)"/>
    <param name="bag" value="$(arg bag)"/>
    <param name="overwrite" value="$(arg overwrite)"/>
    <param name="label" value="$(arg label)"/>
  </node>
</launch>
