# Reference maze MPC protocol (docs/reference_implementation.md section 5.8) on the held-out layouts: 200 agent steps, re-plan every 4,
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
  trials: heldout_40.yaml   # 2 trials on each of the 40 held-out layouts (generated from its seed)
  max_steps: 200
  replan_every: 4
  batch_envs: 80
  record_paths: 80
  single_env_timing: 20
