<launch>
  <!-- The simulated Two-Rooms robot. Drive it with cmd_vel (geometry_msgs/Twist, m/s in the map frame). -->
  <arg name="rate" default="10.0"/>
  <arg name="metres_per_pixel" default="0.1"/>
  <arg name="command_timeout" default="0.5"/>
  <node pkg="pldm" type="two_rooms_sim" name="two_rooms_sim" output="screen">
    <rosparam command="load" file="$(find pldm)/config/ros/two_rooms_sim.yaml"/>
    <param name="rate" value="$(arg rate)"/>
    <param name="metres_per_pixel" value="$(arg metres_per_pixel)"/>
    <param name="command_timeout" value="$(arg command_timeout)"/>
  </node>
</launch>
