# The paper's Ant U-Maze evaluation (docs/envs/ant_umaze.md#evaluation): 10 trials alternating the two one-turn
# tasks of the U, OGBench's reset and 0.5 m success radius, up to 1000 steps (OGBench's episode length; a clean
# gait needs about 200). MPPI as the paper lists it for the Ant: variance 5, 500 samples, lambda 0.0025, with the
# ensemble-uncertainty cost beta 1, gamma 0.9.
planner:
  num_samples: 500
  noise_sigma: 5.0      # a variance, as in the reference
  lambda: 0.0025
  iterations: 1
  max_horizon: 16       # the model's training horizon H
  min_step: 0.0
  max_step: 2.8285      # sqrt(8): no norm bound beyond the motors' per-component [-1, 1] clip
  init_random_rows: 15
  warm_start: reference
  costs:
    - {type: goal, weight: 1.0, l2: false, reduction: sum, saturation: 0.0}
    - {type: uncertainty, weight: 1.0, gamma: 0.9}   # beta 1, gamma 0.9 (paper, K = 5)
  seed: 0
eval:
  trials: 10
  tasks: both
  seed: 1               # eval seeds that tuned nothing
  max_steps: 1000
  replan_every: 1
  batch_envs: 10
  record_paths: 10
  stop_on_success: true
