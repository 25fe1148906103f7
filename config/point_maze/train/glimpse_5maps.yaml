# The glimpse model (ours): fast_5maps' flat latent and trunk, plus a learnt keypoint (a spatial softmax over a small
# second trunk's 16 x 16 features) and a 2-channel wall map of the same features. The predictor reads the map in a
# 5 x 5 window around the keypoint, so that what it learns about a wall beside the agent does not depend on the
# layout; the flat model must learn each training layout's walls as a whole (docs/envs/point_maze.md: its failures on
# held-out layouts are the model's, since the same planner with the true simulator solves all 80 held-out trials).
# Latent: [obs 32 | keypoint 2 | velocity 2 | map 2 x 16 x 16]. Everything else as fast_5maps.yaml.
# Held-out: 65.0 % (52/80), the shipped fast_5maps 83.8 %; not the shipped maze model (docs/envs/point_maze.md).
name: glimpse_5maps
env: point_maze
data:
  generate: ../datasets/maze_5maps_cpu.yaml   # 100k transitions (a tenth of the paper's 1M), into <output>/dataset.npz
loader:
  window: 15
  batch_size: 64
  seed: 0
  normalize: false
model:
  encoder: maze_glimpse
  predictor: glimpse
  input_channels: 3
  image_size: 64
  action_dim: 2
  proprio_dim: 2
  latent_dim: 32
  hidden: 128
  fast_channels: 32
  spatial_channels: 2   # wall-map channels
  spatial_side: 16      # keypoint and map grid
  glimpse_obs: maze_cnn # the obs part is fast_5maps' maze_cnn trunk; the keypoint and map get a trunk of width 8
  ensemble: 1
  tie_ln: true
loss:
  sim: 1.0
  std: 35.026
  cov: 11.925
  std_t: 2.9199
  cov_t: 0.0
  sim_t: 0.10193
  idm: 5.3964
  propio: 1.4108
  vicreg_channels: 34   # the 32 obs dims and the keypoint
  propio_channels: 2    # the velocity (not the carried map)
  idm_channels: 34
  var_cov_all_steps: false
  idm_trained: false
  reduction: mean
optim:
  base_lr: 0.004
  weight_decay: 1.0e-6
  warmup_fraction: 0.1
  epochs: 1
  extra_epoch: false
  max_steps: 6000
run:
  seed: 246
  threads: 1
  log_every: 100
  checkpoint_every: 500
  collapse_std: 0.05
  channels_last: true
probe:
  enabled: true
  epochs: 3
  batches_per_epoch: 100
  eval_batches: 16
