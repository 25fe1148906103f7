# The CPU-fast Diverse-PointMaze model (ours): a 2-layer strided CNN on the raw RGB frame to a 32-d LayerNorm-ed
# latent with the raw velocity appended (34-d), and a residual MLP predictor. A full re-plan (500 samples x 100 steps)
# is a few tens of ms at 1 thread instead of ~10 s for the conv predictor (docs/envs/point_maze.md has the measurements).
# Loss terms are the reference's maze recipe (docs/reference_implementation.md section 5.7); coefficients retuned for a flat LayerNorm-ed latent where noted.
name: fast_5maps
env: point_maze
data:
  generate: ../datasets/maze_5maps_cpu.yaml   # 100k transitions (a tenth of the paper's 1M), into <output>/dataset.npz
loader:
  window: 15          # reference n_steps 15
  batch_size: 64      # reference 128; halved for the CPU budget
  seed: 0
  normalize: false    # identity normaliser, as the reference maze
model:
  encoder: maze_cnn
  predictor: mlp
  input_channels: 3
  image_size: 64
  action_dim: 2
  proprio_dim: 2      # raw velocity appended to the latent
  latent_dim: 32      # observation part of the latent (34-d with the velocity)
  hidden: 128         # predictor width: sets the re-plan cost (500 x 100 MLP steps)
  fast_channels: 32
  ensemble: 1
  tie_ln: true
loss:
  sim: 1.0
  std: 35.026         # reference maze alpha
  cov: 11.925         # reference maze beta
  std_t: 2.9199
  cov_t: 0.0
  sim_t: 0.10193      # reference maze delta
  idm: 5.3964         # reference maze omega (MLP IDM head on the flat latents, frozen random init)
  propio: 1.4108      # predicted vs encoded velocity
  vicreg_channels: 32 # VICReg on the 32 observation dims (not the velocity)
  var_cov_all_steps: false
  idm_trained: false
  reduction: mean
optim:
  base_lr: 0.004      # ours (the reference's 0.041 is for the conv model with GroupNorm)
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
