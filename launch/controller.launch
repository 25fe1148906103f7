<launch>
  <!-- The PLDM MPC controller. checkpoint may be empty: then load one with the load_checkpoint service. -->
  <arg name="checkpoint" default=""/>
  <arg name="rate" default="10.0"/>
  <arg name="sim_rate" default="$(arg rate)"/>
  <arg name="metres_per_pixel" default="0.1"/>
  <arg name="visualize" default="false"/>
  <arg name="num_samples" default="300"/>
  <arg name="horizon" default="40"/>
  <node pkg="pldm" type="pldm_controller" name="pldm_controller" output="screen">
    <rosparam command="load" file="$(find pldm)/config/ros/controller.yaml"/>
    <param name="checkpoint" value="$(arg checkpoint)"/>
    <param name="rate" value="$(arg rate)"/>
    <param name="sim_rate" value="$(arg sim_rate)"/>
    <param name="metres_per_pixel" value="$(arg metres_per_pixel)"/>
    <param name="visualize" value="$(arg visualize)"/>
    <param name="num_samples" value="$(arg num_samples)"/>
    <param name="horizon" value="$(arg horizon)"/>
  </node>
</launch>
