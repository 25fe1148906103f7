<launch>
  <!-- Interactive use in one command: the simulator, the controller with its rollout markers on (visualize) and,
       with rviz:=true, rviz on rviz/two_rooms.rviz (rviz is optional; install_deps.sh installs it with its rviz flag). Then set a
       goal with `rosservice call /pldm_controller/set_goal ...`. rviz defaults to false so that the launch
       checks pass where rviz is not installed. -->
  <arg name="checkpoint" default=""/>
  <arg name="rate" default="10.0"/>
  <arg name="visualize" default="true"/>
  <arg name="rviz" default="false"/>

  <include file="$(find pldm)/launch/two_rooms_sim.launch">
    <arg name="rate" value="$(arg rate)"/>
  </include>
  <include file="$(find pldm)/launch/controller.launch">
    <arg name="checkpoint" value="$(arg checkpoint)"/>
    <arg name="rate" value="$(arg rate)"/>
    <arg name="visualize" value="$(arg visualize)"/>
  </include>
  <node if="$(arg rviz)" pkg="rviz" type="rviz" name="rviz" args="-d $(find pldm)/rviz/two_rooms.rviz"/>
</launch>
