# pldm_controller parameters for a Diverse-PointMaze checkpoint (private, ~); the maze protocol's re-plan schedule
# (every 4 agent steps) with MPPI at the reference's temperature and noise. num_samples and horizon are below the
# reference's 500 x 100 so that a re-plan fits the 4 control ticks it covers at real time on one core.
rate: 25.0              # control ticks per second: one per agent step of point_maze_sim at real time
num_samples: 300        # MPPI samples (reference 500)
horizon: 40             # planning horizon, agent steps (reference min(200 - t, 100))
lambda: 0.0025          # MPPI temperature (reference)
noise_sigma: 5.0        # sampling noise variance (reference)
replan_every: 4         # agent steps between re-plans (reference)
uncertainty_weight: 0.0
warm_start: reference   # the reference's warm start (no shift), as pldm_eval
goal_tolerance: 0.5     # metres: the maze's success distance, checked through the probe
latent_tolerance: 0.05
stop_when_reached: false
observation_timeout: 1.0
visualize: false
visualize_samples: 16
threads: 1
render_service: /point_maze_sim/render_observation
map_frame: map
# planner_config (the base of the other MppiConfig keys: the action-norm bound [0, 1], random initial rows) is set by
# launch/maze_controller.launch to config/ros/maze_planner.yaml.
