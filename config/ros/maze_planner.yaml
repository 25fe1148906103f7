# MppiConfig keys of the maze protocol that pldm_controller has no parameter for (docs/reference_implementation.md section 5.8; the same
# values as config/point_maze/eval/mpc_heldout.yaml). The controller's knobs (num_samples, horizon, lambda,
# noise_sigma, warm_start, seed, uncertainty_weight) override this file.
planner:
  iterations: 1
  min_step: 0.0         # action-norm bound [0, 1] in raw control units (identity normaliser)
  max_step: 1.0
  init_random_rows: 15
