<launch>
  <!-- A Diverse-PointMaze experiment from nothing to a report and a bag: point_maze_sim, the trainer, the controller,
       rosbag record and the experiment runner. Without an existing checkpoint the runner trains one through
       world_model_trainer (train_config into train_output; a small CPU config, a few minutes), then runs `episodes`
       goal trials on held-out layouts through set_goal (the first trials of `trials`, or, with `layout` set, trials
       on that layout alone: a layout string or SET:INDEX such as eval_40:4), scores them from the simulator's
       odometry and writes `report` (JSON, as pldm_eval) and a .png beside it. The launch ends when the runner
       is done (it is required), which also closes the bag. `eval_config` (optional) is a maze eval config whose
       `eval:` keys the arguments below do not set apply too. -->
  <arg name="output" default="$(env HOME)/.ros/pldm_maze_experiment"/>
  <arg name="checkpoint" default=""/>
  <arg name="train_config" default="$(find pldm)/config/ros/maze_experiment_train.yaml"/>
  <arg name="train_output" default="$(arg output)/model"/>
  <arg name="train_max_steps" default="0"/>
  <arg name="layout" default=""/>
  <arg name="trials" default="$(find pldm)/config/point_maze/eval/heldout_40.yaml"/>
  <arg name="episodes" default="10"/>
  <arg name="max_steps" default="200"/>
  <arg name="seed" default="0"/>
  <arg name="eval_config" default=""/>
  <arg name="report" default="$(arg output)/report.json"/>
  <arg name="record" default="true"/>
  <arg name="bag" default="$(arg output)/experiment.bag"/>
  <arg name="rate" default="25.0"/>
  <arg name="num_samples" default="300"/>
  <arg name="horizon" default="40"/>

  <include file="$(find pldm)/launch/point_maze_sim.launch">
    <arg name="rate" value="$(arg rate)"/>
  </include>
  <include file="$(find pldm)/launch/maze_controller.launch">
    <arg name="rate" value="$(arg rate)"/>
    <arg name="num_samples" value="$(arg num_samples)"/>
    <arg name="horizon" value="$(arg horizon)"/>
  </include>
  <node pkg="pldm" type="world_model_trainer" name="world_model_trainer" output="screen"/>

  <node if="$(arg record)" pkg="pldm" type="pldm_record" name="experiment_record" output="log"
        args="$(arg bag) /odom /applied_cmd /cmd_accel /observation /tf /tf_static /point_maze_sim/layout
              /pldm_controller/status /pldm_controller/planned_path"/>

  <node pkg="pldm" type="pldm_experiment_runner" name="pldm_maze_experiment_runner" output="screen"
        required="true">
    <param name="checkpoint" value="$(arg checkpoint)"/>
    <param name="train_config" value="$(arg train_config)"/>
    <param name="train_output" value="$(arg train_output)"/>
    <param name="train_max_steps" value="$(arg train_max_steps)"/>
    <param name="sim" value="/point_maze_sim"/>
    <param name="report" value="$(arg report)"/>
    <param name="eval_config" value="$(arg eval_config)"/>
    <!-- eval keys of the maze's eval config: `episodes` trials (the first of `trials`, or generated on `layout`),
         drawn with seed `seed` -->
    <param name="layout" value="$(arg layout)"/>
    <param name="layouts_dir" value="$(find pldm)/config/point_maze/layouts"/>
    <param name="trials" value="$(arg trials)"/>
    <param name="max_trials" value="$(arg episodes)"/>
    <param name="max_steps" value="$(arg max_steps)"/>
    <param name="trials_seed" value="$(arg seed)"/>
  </node>
</launch>
