<launch>
  <!-- pldm_controller for a Diverse-PointMaze checkpoint: rgb8 observations and the velocity from odom in, cmd_accel
       out, re-planning every 4 agent steps. checkpoint may be empty: then load one with load_checkpoint. -->
  <arg name="checkpoint" default=""/>
  <arg name="rate" default="25.0"/>
  <arg name="num_samples" default="300"/>
  <arg name="horizon" default="40"/>
  <arg name="visualize" default="false"/>
  <node pkg="pldm" type="pldm_controller" name="pldm_controller" output="screen">
    <rosparam command="load" file="$(find pldm)/config/ros/maze_controller.yaml"/>
    <param name="planner_config" value="$(find pldm)/config/ros/maze_planner.yaml"/>
    <param name="checkpoint" value="$(arg checkpoint)"/>
    <param name="rate" value="$(arg rate)"/>
    <param name="num_samples" value="$(arg num_samples)"/>
    <param name="horizon" value="$(arg horizon)"/>
    <param name="visualize" value="$(arg visualize)"/>
  </node>
</launch>
