# Two-Rooms evaluation with the paper's planner settings (noise 5, 500 samples, lambda 0.005, horizon 96).
planner:
  num_samples: 500
  noise_sigma: 5.0          # a variance in normalised action units (std = sqrt(5)), as in the reference
  lambda: 0.005
  iterations: 1             # the reference makes exactly one MPPI update per re-plan
  max_horizon: 96           # horizon = min(remaining steps, 96)
  min_step: 0.0             # action-norm bound in normalised units; 2.45 is ~1.84 px in the env
  max_step: 2.45
  init_random_rows: 15
  warm_start: reference     # keep the nominal; shift only when the horizon shrinks (reference quirk). Or: shift, none
  costs:                    # the objective, a list of cost terms (docs/evaluation.md)
    - {type: goal, weight: 1.0, l2: false, reduction: sum, saturation: 0.0}  # reference: per-dim mean squared latent error summed over the horizon
    - {type: uncertainty, weight: 0.0, gamma: 0.9}  # beta; the paper's Two-Rooms value with K = 5 is 1e-4
  seed: 0
eval:
  episodes: 100
  max_steps: 200
  replan_every: 1
  level: medium             # start and goal in opposite rooms
  seed: 42
  success_distance: 1.41421356237   # mean((p - g)^2) < 1
  batch_envs: 100
  record_paths: 8
