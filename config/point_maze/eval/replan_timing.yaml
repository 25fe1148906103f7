# Re-plan latency only (no success figure): one held-out trial planned once in the batched loop, then
# `single_env_timing` single-environment re-plans at the full horizon of 100 steps with the reference planner
# settings. Used for the faithful conv model, whose full evaluation does not fit 2 CPU cores (docs/envs/point_maze.md).
planner:
  num_samples: 500
  noise_sigma: 5.0
  lambda: 0.0025
  iterations: 1
  max_horizon: 100
  min_step: 0.0
  max_step: 1.0
  init_random_rows: 15
  warm_start: reference
  seed: 0
eval:
  trials: heldout_40.yaml
  max_trials: 1
  max_steps: 100        # horizon min(100 - 0, 100) = 100
  replan_every: 100     # one batched re-plan
  batch_envs: 1
  record_paths: 0
  single_env_timing: 3
