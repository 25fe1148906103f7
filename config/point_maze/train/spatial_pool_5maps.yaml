# The spatial maze model's second version (ours, docs/envs/point_maze.md): spatial_5maps.yaml with three changes, none of
# which got it to plan well (held-out: 18.8 % (15/80), docs/envs/point_maze.md).
# - spatial_pool: s2d, an average pool onto a 12 x 12 grid and a 2x2 stride-2 conv, so a cell's latent keeps where in
#   the cell the agent is (to half a cell);
# - predictor: cell_pool, whose velocity is one vector updated from the grid's features averaged over all cells (the
#   agent's wall context reaches it), instead of velocity planes updated cell by cell;
# - std_t 60 (20x the reference's 2.92) and propio 10 (7x): with the reference's values the latent never leaves the
#   plateau on which it does not encode the agent (std_t stays at 0.98); the flat model leaves it by step ~2,000.
name: spatial_pool_5maps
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
  predictor: cell_pool
  input_channels: 3
  image_size: 64
  action_dim: 2
  proprio_dim: 2      # velocity broadcast to 2 planes
  spatial_channels: 4 # latent channels per cell
  spatial_side: 6     # the 6 x 6 maze grid (border included) that the crop shows
  spatial_pool: s2d   # a 2x2 stride-2 conv from a 12 x 12 pool: sub-cell position kept
  fast_channels: 16   # encoder conv width
  hidden: 16          # predictor channels: sets the re-plan cost
  ensemble: 1
loss:
  sim: 1.0
  std: 35.026         # reference maze alpha
  cov: 11.925         # reference maze beta
  std_t: 60.0         # ours, 20x the reference maze value 2.9199 (see the header)
  cov_t: 0.0
  sim_t: 0.10193      # reference maze delta
  idm: 5.3964         # reference maze omega (conv IDM head on the latent maps, frozen random init)
  propio: 10.0        # ours, 7x the reference maze value 1.4108 (see the header)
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
  max_steps: 6000     # reduced schedule for the 30-minute CPU budget (~4.5 epochs of 1343 batches); 18 min 55 s here with an evaluation beside it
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
