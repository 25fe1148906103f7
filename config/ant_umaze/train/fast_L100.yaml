# A CPU-scale PLDM on Ant U-Maze at trajectory length 100 (ours; docs/envs/ant_umaze.md#a-cpu-scale-recipe): the
# paper's losses and coefficients on narrower networks (x, y embedded to 64 instead of 256, predictor width 128
# instead of 256, residual predictions), an ensemble of 5, 1M transitions instead of 5M and 3 epochs instead of 5.
name: fast_L100
env: ant_umaze
data:
  generate: ../datasets/explore_L100.yaml   # generated into <output>/dataset.npz on first use
  transitions: 1000000     # the first 10,000 episodes of the 5M set's protocol (same draws)
eval_config: ../eval/paper.yaml
loader:
  window: 17          # H = 16 predictions
  batch_size: 64
  seed: 0
  normalize: false    # the raw state: the encoder's LayerNorms normalise
model:
  encoder: ant_mlp
  predictor: ant_residual   # ours: z' = LN(z + MLP([z, a]))
  action_dim: 8
  proprio_dim: 27
  hidden: 128
  xy_embed: 64
  ensemble: 5
loss:
  sim: 0.7033          # 64 / 91 and 27 / 91: the prediction error averaged over all 91 latent dims
  propio: 0.2967
  std: 26.2           # alpha
  cov: 0.5            # beta
  std_t: 0.0
  cov_t: 0.0
  sim_t: 8.1          # delta
  idm: 0.58           # omega
  vicreg_channels: 64   # variance and covariance on the xy embedding only
  reduction: mean
optim:
  base_lr: 0.003      # the paper's rate for this length
  epochs: 3
  extra_epoch: false
  max_steps: 0
run:
  seed: 0
  threads: 1
  log_every: 100
  checkpoint_every: 1000
probe:
  enabled: true
  epochs: 2
  batches_per_epoch: 50
  eval_batches: 8
