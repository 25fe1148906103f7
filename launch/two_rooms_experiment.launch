<launch>
  <!-- From nothing to a report and a bag: the simulator, the trainer, the controller, rosbag record and the
       experiment runner. Without an existing checkpoint the runner trains one through world_model_trainer
       (train_config into train_output), then runs `episodes` goal episodes through set_goal, scores them from the
       simulator's odometry and writes `report` (JSON, as pldm_eval) and a .png beside it. The launch ends when the
       runner is done (it is required), which also closes the bag. `eval_config` (optional) is a Two-Rooms eval
       config whose `eval:` keys the arguments below do not set apply too. `checkpoint` may be of any method;
       `method` (gcbc, gciql, hiql, crl, hilp) trains that baseline's CPU-scale config instead of the PLDM model. -->
  <arg name="output" default="$(env HOME)/.ros/pldm_experiment"/>
  <arg name="checkpoint" default=""/>
  <arg name="method" default=""/>
  <arg name="train_config" default="$(eval find('pldm') + ('/config/ros/experiment_train.yaml' if arg('method') == '' else '/config/two_rooms/train/baselines/' + arg('method') + '.yaml'))"/>
  <arg name="train_output" default="$(arg output)/model"/>
  <arg name="train_max_steps" default="0"/>
  <arg name="episodes" default="10"/>
  <arg name="level" default="easy"/>
  <arg name="max_steps" default="50"/>
  <arg name="seed" default="42"/>
  <arg name="eval_config" default=""/>
  <arg name="report" default="$(arg output)/report.json"/>
  <arg name="record" default="true"/>
  <arg name="bag" default="$(arg output)/experiment.bag"/>
  <arg name="visualize" default="true"/>
  <arg name="rviz" default="false"/>
  <arg name="rate" default="10.0"/>
  <!-- Planner knobs of the controller; empty = the checkpoint's recommended planner (or the defaults). -->
  <arg name="num_samples" default=""/>
  <arg name="horizon" default=""/>

  <include file="$(find pldm)/launch/two_rooms_sim.launch">
    <arg name="rate" value="$(arg rate)"/>
  </include>
  <include file="$(find pldm)/launch/controller.launch">
    <arg name="rate" value="$(arg rate)"/>
    <arg name="visualize" value="$(arg visualize)"/>
    <arg name="num_samples" value="$(arg num_samples)"/>
    <arg name="horizon" value="$(arg horizon)"/>
  </include>
  <node pkg="pldm" type="world_model_trainer" name="world_model_trainer" output="screen"/>

  <node if="$(arg record)" pkg="pldm" type="pldm_record" name="experiment_record" output="log"
        args="$(arg bag) /odom /applied_cmd /cmd_vel /observation /tf /tf_static
              /pldm_controller/status /pldm_controller/planned_path /pldm_controller/rollouts"/>

  <node pkg="pldm" type="pldm_experiment_runner" name="pldm_experiment_runner" output="screen" required="true">
    <param name="checkpoint" value="$(arg checkpoint)"/>
    <param name="train_config" value="$(arg train_config)"/>
    <param name="train_output" value="$(arg train_output)"/>
    <param name="train_max_steps" value="$(arg train_max_steps)"/>
    <param name="sim" value="/two_rooms_sim"/>
    <param name="report" value="$(arg report)"/>
    <param name="eval_config" value="$(arg eval_config)"/>
    <!-- eval keys of Two-Rooms' eval config -->
    <param name="episodes" value="$(arg episodes)"/>
    <param name="level" value="$(arg level)"/>
    <param name="max_steps" value="$(arg max_steps)"/>
    <param name="seed" value="$(arg seed)"/>
  </node>

  <node if="$(arg rviz)" pkg="rviz" type="rviz" name="rviz" args="-d $(find pldm)/rviz/two_rooms.rviz"/>
</launch>
