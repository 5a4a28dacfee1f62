<launch>
  <!-- Live training graphs: total reward and max Q per episode (`result`), the chosen action (`get_action`) -->
  <node pkg="turtlebot3_dqn" type="result_graph" name="result_graph" output="screen"/>
  <node pkg="turtlebot3_dqn" type="action_graph" name="action_graph" output="screen"/>
</launch>
