# Two-Rooms good-quality dataset: the paper's best case (T = 91, 3M transitions, ~35 % door-passing).
# Reference: pldm_envs/wall/configs/good_quality_data.yaml + generate_data.py --num_transitions 3000000
# (the reference rounds up to whole 1024-trajectory batches: 3,041,280 rows; we store round(3M / 90) = 33,333 trajectories).
env: two_rooms                  # pldm_generate takes the environment from here
name: good_quality
transitions: 3000000      # rows; the dataset holds round(transitions / (episode_length - 1)) trajectories
seed: 0
episode_length: 91        # states generated per trajectory (reference n_steps); episode_length - 1 rows are stored
batch_size: 1024          # the door-crossing quota applies per batch of this many trajectories
door_crossing_rate: 0.6   # reference cross_wall_rate: the first 60 % of each batch is built to pass the door
collision: reject         # reference generator: a blocked move leaves the agent in place ("slide" = eval dynamics)
actions:
  good_kappa: 5.0         # Von Mises concentration of heading increments (reference action_angle_noise 0.2)
  random_kappa: 1.0e-6    # the uniform-random generator (reference action_angle_noise 1e6)
  step_mean: 1.0          # step size ~ TruncNormal(mean, std, [min, max]) px; the paper's "U[0, 2.45]" is wrong
  step_std: 0.4
  step_min: 0.2
  step_max: 1.8
non_random_fraction: 1.0  # share of trajectories from the good generator (the rest: uniform random)
wall_crossing_rate: null  # null = off; otherwise select exactly this share of door-passing trajectories
geometry:                 # the fixed layout of every paper experiment
  img_size: 65
  border_wall_loc: 5
  wall_x: 32
  wall_width: 3
  door_y: 10
  door_space: 4
  dot_std: 1.3
