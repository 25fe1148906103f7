<launch>
  <!-- An Ant U-Maze experiment from nothing to a report and a bag: ant_umaze_sim, the trainer, the controller,
       rosbag record and the experiment runner. Without an existing checkpoint the runner trains one through
       world_model_trainer (train_config into train_output; its dataset is generated with the shipped directional
       expert), then runs `episodes` trials of the paper's tasks (alternating the two one-turn tasks of the U) through
       set_goal, scores them from the simulator's odometry and writes `report` (JSON, as pldm_eval) and a .png beside
       it. The launch ends when the runner is done (it is required), which also closes the bag. `eval_config` is an
       Ant eval config; the arguments below override its `eval:` keys. -->
  <arg name="output" default="$(env HOME)/.ros/pldm_ant_experiment"/>
  <arg name="checkpoint" default=""/>
  <arg name="train_config" default="$(find pldm)/config/ros/ant_experiment_train.yaml"/>
  <arg name="train_output" default="$(arg output)/model"/>
  <arg name="train_max_steps" default="0"/>
  <arg name="episodes" default="10"/>
  <arg name="max_steps" default="1000"/>
  <arg name="seed" default="1"/>
  <arg name="eval_config" default="$(find pldm)/config/ant_umaze/eval/paper.yaml"/>
  <arg name="report" default="$(arg output)/report.json"/>
  <arg name="record" default="true"/>
  <arg name="bag" default="$(arg output)/experiment.bag"/>
  <arg name="rate" default="10.0"/>
  <arg name="num_samples" default="500"/>
  <arg name="horizon" default="16"/>

  <include file="$(find pldm)/launch/ant_umaze_sim.launch">
    <arg name="rate" value="$(arg rate)"/>
  </include>
  <node pkg="pldm" type="pldm_controller" name="pldm_controller" output="screen">
    <param name="rate" value="$(arg rate)"/>
    <param name="num_samples" value="$(arg num_samples)"/>
    <param name="horizon" value="$(arg horizon)"/>
  </node>
  <node pkg="pldm" type="world_model_trainer" name="world_model_trainer" output="screen"/>

  <node if="$(arg record)" pkg="pldm" type="pldm_record" name="experiment_record" output="log"
        args="$(arg bag) /odom /joint_states /applied_effort /effort_cmd /tf /tf_static /ant_umaze_sim/maze
              /pldm_controller/status"/>

  <node pkg="pldm" type="pldm_experiment_runner" name="pldm_ant_experiment_runner" output="screen" required="true">
    <param name="checkpoint" value="$(arg checkpoint)"/>
    <param name="train_config" value="$(arg train_config)"/>
    <param name="train_output" value="$(arg train_output)"/>
    <param name="train_max_steps" value="$(arg train_max_steps)"/>
    <param name="sim" value="/ant_umaze_sim"/>
    <param name="report" value="$(arg report)"/>
    <param name="eval_config" value="$(arg eval_config)"/>
    <param name="trials" value="$(arg episodes)"/>
    <param name="max_steps" value="$(arg max_steps)"/>
    <param name="seed" value="$(arg seed)"/>
  </node>
</launch>
