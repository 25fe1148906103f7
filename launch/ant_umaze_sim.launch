<launch>
  <!-- The simulated Ant in the U-maze. Drive it with effort_cmd (std_msgs/Float64MultiArray: 8 efforts in [-1, 1] in
       actuator order hip_4, ankle_4, hip_1, ankle_1, hip_2, ankle_2, hip_3, ankle_3); it publishes joint_states,
       odom, applied_effort, tf and ~maze (docs/ros.md). 10 Hz is real time. -->
  <arg name="rate" default="10.0"/>
  <arg name="command_timeout" default="0.5"/>
  <arg name="start_x" default="0.0"/>
  <arg name="start_y" default="0.0"/>
  <node pkg="pldm" type="ant_umaze_sim" name="ant_umaze_sim" output="screen">
    <param name="rate" value="$(arg rate)"/>
    <param name="command_timeout" value="$(arg command_timeout)"/>
    <param name="start_x" value="$(arg start_x)"/>
    <param name="start_y" value="$(arg start_y)"/>
  </node>
</launch>
