<launch>
  <!-- The simulated Diverse-PointMaze agent. Drive it with cmd_accel (geometry_msgs/Accel: linear.x/y are the
       actuator controls in [-1, 1], map axes). layout: a layout string; empty: layout_set / layout_index. -->
  <arg name="rate" default="25.0"/>
  <arg name="layout" default=""/>
  <arg name="layout_set" default="eval_40"/>
  <arg name="layout_index" default="4"/>
  <arg name="command_timeout" default="0.5"/>
  <node pkg="pldm" type="point_maze_sim" name="point_maze_sim" output="screen">
    <rosparam command="load" file="$(find pldm)/config/ros/point_maze_sim.yaml"/>
    <param name="layouts_dir" value="$(find pldm)/config/point_maze/layouts"/>
    <param name="rate" value="$(arg rate)"/>
    <param name="layout" value="$(arg layout)"/>
    <param name="layout_set" value="$(arg layout_set)"/>
    <param name="layout_index" value="$(arg layout_index)"/>
    <param name="command_timeout" value="$(arg command_timeout)"/>
  </node>
</launch>
