# A CPU-fast Diverse-PointMaze model with a spatial latent (ours): one latent pixel per maze cell (4 channels + the
# velocity as 2 planes = 6 x 6 x 6), from a 3-conv encoder and an average pool onto the 6 x 6 cell grid, and a residual
# 3x3-conv predictor (hidden 16) that sees each cell's walls locally, as the paper's MeNet6 + conv predictor do.
# About 45 kMAC per sample-step against the conv predictor's 13.6 M, so a full re-plan (500 x 100) stays near the
# flat model's. Loss terms: the reference maze recipe (docs/reference_implementation.md section 5.7), made for a spatial
# latent. Held-out: 33.8 % (27/80), not the shipped maze model (docs/envs/point_maze.md).
name: spatial_5maps
env: point_maze
data:
  generate: ../datasets/maze_5maps_cpu.yaml   # 100k transitions (a tenth of the paper's 1M), into <output>/dataset.npz
loader:
  window: 15          # reference n_steps 15
  batch_size: 64      # reference 128; halved for the CPU budget
  seed: 0
  normalize: false    # identity normaliser, as the reference maze
model:
  encoder: maze_spatial
  predictor: cell_conv
  input_channels: 3
  image_size: 64
  action_dim: 2
  proprio_dim: 2      # velocity broadcast to 2 planes
  spatial_channels: 4 # latent channels per cell
  spatial_side: 6     # the 6 x 6 maze grid (border included) that the crop shows
  fast_channels: 16   # encoder conv width
  hidden: 16          # predictor channels: sets the re-plan cost
  ensemble: 1
loss:
  sim: 1.0
  std: 35.026         # reference maze alpha
  cov: 11.925         # reference maze beta
  std_t: 2.9199
  cov_t: 0.0
  sim_t: 0.10193      # reference maze delta
  idm: 5.3964         # reference maze omega (conv IDM head on the latent maps, frozen random init)
  propio: 1.4108      # predicted vs encoded velocity
  vicreg_channels: 4  # VICReg on the 4 observation channels (144 dims), not the velocity planes
  var_cov_all_steps: false
  idm_trained: false
  reduction: mean
optim:
  base_lr: 0.004      # ours, as fast_5maps (the reference's 0.041 is for MeNet6 with GroupNorm)
  weight_decay: 1.0e-6
  warmup_fraction: 0.1
  epochs: 1
  extra_epoch: false
  max_steps: 6000     # reduced schedule for the 30-minute CPU budget (~4.5 epochs of 1343 batches); 18 min here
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
