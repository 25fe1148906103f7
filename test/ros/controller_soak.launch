<launch>
  <!-- The controller soak (scripts/soak.sh controller): two_rooms_sim + pldm_controller as the launch files start
       them, and pldm_controller_soak, which sets goals and avoid targets, floods the target topic and the
       observation topic, swaps checkpoints and writes a JSON report. roslaunch ends when the soak node does. -->
  <arg name="checkpoints"/>  <!-- comma-separated checkpoint.pt paths, swapped in turn -->
  <arg name="duration" default="600"/>
  <arg name="report" default="controller_soak.json"/>
  <arg name="seed" default="0"/>
  <include file="$(find pldm)/launch/two_rooms_sim.launch"/>
  <include file="$(find pldm)/launch/controller.launch">
    <arg name="checkpoint" value="$(eval arg('checkpoints').split(',')[0])"/>
  </include>
  <node pkg="pldm" type="pldm_controller_soak" name="pldm_controller_soak" required="true" output="screen">
    <param name="checkpoints" value="$(arg checkpoints)"/>
    <param name="duration" value="$(arg duration)"/>
    <param name="report" value="$(arg report)"/>
    <param name="seed" value="$(arg seed)"/>
  </node>
</launch>
