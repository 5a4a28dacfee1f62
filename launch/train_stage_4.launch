<launch>
  <!-- Train on stage 4: the simulator (lockstep by default) and the training node, with one master.
       roslaunch launch/train_stage_4.launch algorithm:=d3qn seed:=0 save_dir:=$HOME/tb3/stage_4_d3qn
       real_time:=true runs the simulator at real_time_factor (Gazebo-like) and the reference obstacle movers
       resume:=PATH.pt continues from a checkpoint (weights, epsilon, episode). -->
  <arg name="preset" default="stage_4" doc="task preset trained (its world must be stage_4's)"/>
  <arg name="robot" default="burger" doc="burger | waffle_pi: the task's robot (the simulator's model:=)"/>
  <arg name="lidar_beams" default="24" doc="the preset's lidar.beams"/>
  <arg name="algorithm" default="d3qn"/>
  <arg name="episodes" default="3000"/>
  <arg name="seed" default="0"/>
  <arg name="save_dir" default=""/>
  <arg name="save_every" default="10"/>
  <arg name="resume" default=""/>
  <arg name="real_time" default="false"/>
  <arg name="real_time_factor" default="1.0"/>
  <arg name="gui" default="false"/>
  <arg name="noise_seeding" default="per_reset" doc="per_reset: each episode sees other lidar noise (reproducible); fixed: the same noise after every reset"/>
  <arg name="rviz" default="false" doc="true: rviz with the robot model, scan, odometry, goal and obstacles"/>
  <arg name="graphs" default="false" doc="also open result_graph and action_graph"/>
  <include file="$(find tb3_sim_bullet)/launch/turtlebot3_stage_4.launch">
    <arg name="lockstep" value="$(eval not real_time)"/>
    <arg name="real_time_factor" value="$(arg real_time_factor)"/>
    <arg name="seed" value="$(arg seed)"/>
    <arg name="noise_seeding" value="$(arg noise_seeding)"/>
    <arg name="lidar_beams" value="$(arg lidar_beams)"/>
    <arg name="model" value="$(arg robot)"/>
    <arg name="gui" value="$(arg gui)"/>
    <arg name="rviz" value="$(arg rviz)"/>
    <arg name="scripted_motion" value="$(eval not real_time)"/>
  </include>
  <include file="$(find turtlebot3_dqn)/launch/turtlebot3_dqn_stage_4.launch">
    <arg name="preset" value="$(arg preset)"/>
    <arg name="algorithm" value="$(arg algorithm)"/>
    <arg name="episodes" value="$(arg episodes)"/>
    <arg name="seed" value="$(arg seed)"/>
    <arg name="save_dir" value="$(arg save_dir)"/>
    <arg name="save_every" value="$(arg save_every)"/>
    <arg name="resume" value="$(arg resume)"/>
    <arg name="movers" value="$(arg real_time)"/>
  </include>
  <include if="$(arg graphs)" file="$(find turtlebot3_dqn)/launch/result_graph.launch"/>
</launch>
