# The planner with a perfect model and the ideal latent distance: the held-out protocol of mpc_heldout.yaml, run by
# pldm_eval --planner-model simulator --env point_maze, scoring samples by the squared shortest path round the walls.
planner:
  num_samples: 500
  noise_sigma: 5.0      # a variance, as in the reference
  lambda: 0.0025
  iterations: 1
  max_horizon: 100
  min_step: 0.0
  max_step: 1.0         # raw action units (identity normaliser)
  init_random_rows: 15
  warm_start: reference
  seed: 0
eval:
  trials: heldout_40.yaml   # 2 trials on each of the 40 held-out layouts (generated from its seed)
  max_steps: 200
  replan_every: 4
  batch_envs: 80
  record_paths: 80
  single_env_timing: 20
oracle:
  cost: geodesic          # squared: the squared straight-line distance (the default)
  grid_resolution: 0.05   # of the geodesic field, qpos units
  batch_envs: 8           # trials planned together
