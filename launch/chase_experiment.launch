<launch>
  <!-- The chase end to end (docs/chase.md): the simulator, the chaser, the controller planning to keep away from
       it, rosbag record and the experiment runner. Without an existing checkpoint the runner trains one through
       world_model_trainer (train_config into train_output), as two_rooms_experiment.launch does. It then runs
       `episodes` seeded chase episodes: each holds the chaser, places the robot and the chaser at the episode's
       starts, points the controller's set_avoid_target at /chaser/pose and releases the chaser at `chaser_speed`
       px per step for `max_steps` simulator steps. The report (JSON, as pldm_eval writes it: the escape rate, and
       per episode the minimum distance and the step of the catch) and its .png go to `report`; the launch ends
       when the runner is done. controller:=false runs the same episodes with no controller (the Zero floor).
       The episodes and the planner come from `eval_config` (config/two_rooms/eval/chase.yaml); the arguments
       below override its eval keys. -->
  <arg name="output" default="$(env HOME)/.ros/pldm_chase"/>
  <arg name="checkpoint" default=""/>
  <arg name="train_config" default="$(find pldm)/config/ros/experiment_train.yaml"/>
  <arg name="train_output" default="$(arg output)/model"/>
  <arg name="train_max_steps" default="0"/>
  <arg name="eval_config" default="$(find pldm)/config/two_rooms/eval/chase.yaml"/>
  <arg name="episodes" default="10"/>
  <arg name="max_steps" default="100"/>
  <arg name="seed" default="42"/>
  <arg name="chaser_speed" default="1.0"/>
  <arg name="starts" default="mixed"/>  <!-- mixed | same_room | opposite_rooms -->
  <arg name="controller" default="true"/>
  <arg name="report" default="$(arg output)/report.json"/>
  <arg name="record" default="true"/>
  <arg name="bag" default="$(arg output)/experiment.bag"/>
  <arg name="visualize" default="false"/>
  <arg name="rviz" default="false"/>
  <arg name="rate" default="10.0"/>

  <include file="$(find pldm)/launch/two_rooms_sim.launch">
    <arg name="rate" value="$(arg rate)"/>
  </include>
  <include file="$(find pldm)/launch/chaser.launch">
    <arg name="rate" value="$(arg rate)"/>
    <arg name="speed" value="0.0"/>  <!-- held until an episode releases it -->
  </include>
  <include if="$(arg controller)" file="$(find pldm)/launch/controller.launch">
    <arg name="rate" value="$(arg rate)"/>
    <arg name="visualize" value="$(arg visualize)"/>
    <arg name="planner_config" value="$(arg eval_config)"/>
  </include>
  <node pkg="pldm" type="world_model_trainer" name="world_model_trainer" output="screen"/>

  <node if="$(arg record)" pkg="pldm" type="pldm_record" name="chase_record" output="log"
        args="$(arg bag) /odom /applied_cmd /cmd_vel /observation /tf /tf_static /chaser/pose /chaser/marker
              /pldm_controller/status /pldm_controller/planned_path"/>

  <node pkg="pldm" type="pldm_experiment_runner" name="pldm_experiment_runner" output="screen" required="true">
    <param name="checkpoint" value="$(arg checkpoint)"/>
    <param name="train_config" value="$(arg train_config)"/>
    <param name="train_output" value="$(arg train_output)"/>
    <param name="train_max_steps" value="$(arg train_max_steps)"/>
    <param name="sim" value="/two_rooms_sim"/>
    <param name="chaser" value="/chaser"/>
    <param name="controller" value="$(eval '/pldm_controller' if arg('controller') else '')"/>
    <param name="report" value="$(arg report)"/>
    <param name="eval_config" value="$(arg eval_config)"/>
    <!-- eval keys of the chase config -->
    <param name="episodes" value="$(arg episodes)"/>
    <param name="max_steps" value="$(arg max_steps)"/>
    <param name="seed" value="$(arg seed)"/>
    <param name="chaser_speed" value="$(arg chaser_speed)"/>
    <param name="starts" value="$(arg starts)"/>
  </node>

  <node if="$(arg rviz)" pkg="rviz" type="rviz" name="rviz" args="-d $(find pldm)/rviz/two_rooms.rviz"/>
</launch>
