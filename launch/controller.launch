<launch>
  <!-- The controller: any registered method's checkpoint (PLDM is planned through with MPPI). checkpoint may be empty: then load one with the load_checkpoint service. -->
  <arg name="checkpoint" default=""/>
  <arg name="rate" default="10.0"/>
  <arg name="sim_rate" default="$(arg rate)"/>
  <arg name="metres_per_pixel" default="0.1"/>
  <arg name="visualize" default="false"/>
  <!-- Planner knobs: empty = the checkpoint's recommended planner where it records one, else the defaults
       (config/ros/controller.yaml says which). A value given overrides either. -->
  <arg name="num_samples" default=""/>
  <arg name="horizon" default=""/>
  <arg name="warm_start" default=""/>
  <arg name="planner_config" default=""/>
  <node pkg="pldm" type="pldm_controller" name="pldm_controller" output="screen">
    <rosparam command="load" file="$(find pldm)/config/ros/controller.yaml"/>
    <param name="checkpoint" value="$(arg checkpoint)"/>
    <param name="rate" value="$(arg rate)"/>
    <param name="sim_rate" value="$(arg sim_rate)"/>
    <param name="metres_per_pixel" value="$(arg metres_per_pixel)"/>
    <param name="visualize" value="$(arg visualize)"/>
    <param if="$(eval arg('num_samples') != '')" name="num_samples" value="$(arg num_samples)"/>
    <param if="$(eval arg('horizon') != '')" name="horizon" value="$(arg horizon)"/>
    <param if="$(eval arg('warm_start') != '')" name="warm_start" value="$(arg warm_start)"/>
    <param if="$(eval arg('planner_config') != '')" name="planner_config" value="$(arg planner_config)"/>
  </node>
</launch>
