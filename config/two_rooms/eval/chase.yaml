# The chase (docs/chase.md): a chaser pursues the agent along the shortest path through the door, and the agent
# must keep at least 1.4 px away for 100 steps. Any goal-reaching model is reused unchanged: its target observation
# is the chaser, rendered every step. `pldm_eval --config config/two_rooms/eval/chase.yaml --checkpoint C` scores a
# PLDM or HILP checkpoint; `--method zero|random --env two_rooms` the floors.
planner:                    # the goal task's planner (eval/fast.yaml) with the objective inverted
  num_samples: 500
  noise_sigma: 5.0
  lambda: 0.005
  iterations: 1
  max_horizon: 32           # ours: the best of 8, 16, 32 and 96 on eval seed 42 (docs/chase.md); the goal task uses 96
  min_step: 0.0
  max_step: 2.45
  init_random_rows: 15
  warm_start: reference
  costs:
    # minus the per-step mean squared latent distance to the chaser, summed over the horizon and saturated at 0.2
    # (ours: without it the agent runs to the farthest corner and is trapped there), with the chaser forecast as a
    # pursuer closing in on the agent by 0.25 px a step through the model (ours: the paper's chaser stands still
    # over the plan; docs/chase.md)
    - {type: avoid, weight: 1.0, reduction: sum, saturation: 0.2, pursuit_step: 0.25}
  seed: 0
random:                     # the Random floor's actions
  max_norm: 1.84            # px: the planner's bound (max_step 2.45 normalised)
  seed: 0
eval:
  task: chase
  episodes: 100
  max_steps: 100
  replan_every: 1
  seed: 42                  # the tuning seed; report on others (docs/chase.md)
  chaser_speed: 1.0         # px per step (the paper's headline speed)
  catch_distance: 1.4       # px (the paper's success test: at least 1.4 px apart at every step)
  starts: mixed             # half in the agent's room 8-16 px away, half in the other room
  start_distance_min: 8.0
  start_distance_max: 16.0
  batch_envs: 100
  record_paths: 8
  single_env_timing: 20     # one robot re-planned alone 20 times, the chaser re-encoded each time (latency)
