# Reference maze MPC protocol (docs/reference_implementation.md section 5.8) on the OOD groups (section 5.9): 200
# agent steps, re-plan every 4,
# horizon min(200 - t, 100), MPPI variance 5 / 500 samples / lambda 0.0025, action-norm bound [0, 1].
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
  trials: ood_5maps.yaml     # OOD groups D_min = 1..8 plus the training layouts (180 trials)
  max_steps: 200
  replan_every: 4
  batch_envs: 90
  record_paths: 180
  single_env_timing: 20
