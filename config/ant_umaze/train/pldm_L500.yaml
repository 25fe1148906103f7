# The paper's Ant U-Maze model at trajectory length 500 (docs/envs/ant_umaze.md#pldm-on-the-ant): the ant_mlp encoder
# (x, y embedded to 256, the other 27 state dims passed through) and an ensemble of 5 MLP predictors, 1,072,007
# parameters; VICReg on the 256 xy dims; 5 epochs, batch 64, H = 16; learning rate 0.001 for this length.
name: pldm_ant_L500
env: ant_umaze
data:
  generate: ../datasets/explore_L500.yaml   # 5M transitions; generated into <output>/dataset.npz on first use
eval_config: ../eval/paper.yaml
loader:
  window: 17          # H = 16 predictions
  batch_size: 64
  seed: 0
  normalize: false    # the raw state: the encoder's LayerNorms normalise
model:
  encoder: ant_mlp
  predictor: ant_mlp
  action_dim: 8
  proprio_dim: 27
  hidden: 256
  ensemble: 5
loss:
  sim: 0.9046          # 256 / 283 and 27 / 283: the prediction error averaged over all 283 latent dims, as the
  propio: 0.0954       # paper's loss compares whole latents (sim alone sees only the VICReg channels)
  std: 26.2           # alpha
  cov: 0.5            # beta
  std_t: 0.0
  cov_t: 0.0
  sim_t: 8.1          # delta
  idm: 0.58           # omega
  vicreg_channels: 256  # variance and covariance on the xy embedding only
  reduction: mean
optim:
  base_lr: 0.001
  epochs: 5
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
