<launch>
  <!-- Drive a trained model to every goal and write a run folder (tb3_drl.py), on stage 4.
       roslaunch launch/infer_stage_4.launch model:=$(pwd)/src/turtlebot3_dqn/save_model/stage_4_d3qn.pt out:=$(pwd)/runs/s4_d3qn
       The simulator runs in lockstep (deterministic, fast); real_time:=true runs it at real_time_factor. -->
  <arg name="model"/>
  <arg name="out"/>
  <arg name="goals" default="$(find turtlebot3_dqn)/../../goals_stage_4.txt"/>
  <arg name="max_steps" default="0" doc="0: the task's step limit (termination.max_steps)"/>
  <arg name="preset" default="" doc="task preset; empty: the one the model was trained on"/>
  <arg name="robot" default="burger" doc="burger | waffle_pi: the task's robot (the simulator's model:=)"/>
  <arg name="lidar_beams" default="24" doc="the task's lidar.beams (11 for seed001_*, 37 for seed004*)"/>
  <arg name="reset_each_episode" default="false"/>
  <arg name="bag" default="false"/>
  <arg name="overwrite" default="false"/>
  <arg name="label" default=""/>
  <arg name="seed" default="0"/>
  <arg name="real_time" default="false"/>
  <arg name="real_time_factor" default="1.0"/>
  <arg name="gui" default="false"/>
  <arg name="rviz" default="false" doc="true: rviz with the robot model, scan, odometry, goal and obstacles"/>
  <arg name="simulator" default="true" doc="false: use the simulator already running on this master (one /gazebo per master; a second one refuses to start)"/>
  <include if="$(arg simulator)" file="$(find tb3_sim_bullet)/launch/turtlebot3_stage_4.launch">
    <arg name="lockstep" value="$(eval not real_time)"/>
    <arg name="real_time_factor" value="$(arg real_time_factor)"/>
    <arg name="seed" value="$(arg seed)"/>
    <arg name="lidar_beams" value="$(arg lidar_beams)"/>
    <arg name="model" value="$(arg robot)"/>
    <arg name="gui" value="$(arg gui)"/>
    <arg name="rviz" value="$(arg rviz)"/>
  </include>
  <!-- not required="true": a clean finish ends the launch through ~end_launch, without roslaunch's red "died" line -->
  <node pkg="turtlebot3_dqn" type="tb3_drl.py" name="tb3_drl" output="screen">
    <param name="end_launch" value="true"/>
    <param name="model" value="$(arg model)"/>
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
