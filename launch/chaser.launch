<launch>
  <!-- The chase task's pursuer (docs/chase.md): follows the robot's odometry along the shortest path through the
       door at `speed` px per simulator step; publishes ~pose and ~marker. Point pldm_controller's set_avoid_target
       at it with target_topic: /chaser/pose. -->
  <arg name="speed" default="1.0"/>
  <arg name="rate" default="10.0"/>  <!-- the simulator's step rate -->
  <arg name="metres_per_pixel" default="0.1"/>
  <arg name="start_x" default="1.6"/>
  <arg name="start_y" default="1.6"/>
  <node pkg="pldm" type="chaser" name="chaser" output="screen">
    <param name="speed" value="$(arg speed)"/>
    <param name="rate" value="$(arg rate)"/>
    <param name="metres_per_pixel" value="$(arg metres_per_pixel)"/>
    <param name="start_x" value="$(arg start_x)"/>
    <param name="start_y" value="$(arg start_y)"/>
  </node>
</launch>
