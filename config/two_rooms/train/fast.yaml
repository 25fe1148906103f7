# The CPU-fast Two-Rooms world model (ours): a 3-layer strided CNN to a 32-d latent and a residual MLP predictor.
# It trains and plans an order of magnitude faster than the paper's IMPALA + GRU on 2 CPU cores (docs/models.md).
# Losses, normalisation and schedule shape are the reference's seqlen90_3M recipe.
name: fast
env: two_rooms
data:
  generate: ../datasets/good_quality.yaml   # generated into <output>/dataset.npz on first use
  transitions: 3000000
loader:
  window: 16          # frames per training sample (reference offline_wall_config.n_steps)
  batch_size: 64
  seed: 0
  normalize: true     # per-frame min-max + per-channel standardisation (reference data.normalize)
model:
  encoder: fast_cnn
  predictor: mlp
  latent_dim: 32
  hidden: 256
  fast_channels: 32
  ensemble: 1
  tie_ln: true        # the predictor's output LayerNorm is the encoder's (as the reference's tie_backbone_ln)
loss:
  sim: 1.0
  std: 3.9843
  cov: 6.9238
  std_t: 0.24535
  cov_t: 0.0
  sim_t: 0.74242
  idm: 1.072
  var_cov_all_steps: false   # reference: t = 0 only (paper: every t)
  idm_trained: false         # reference: frozen random IDM head (paper: trained)
  reduction: mean            # reference: means (paper: sums)
optim:
  base_lr: 0.0028            # peak = base_lr * 64 / 256
  weight_decay: 1.0e-6
  warmup_fraction: 0.1
  epochs: 1
  extra_epoch: false
  max_steps: 6000            # reduced schedule that fits the 15-minute CPU budget
run:
  seed: 101
  threads: 1
  log_every: 100
  checkpoint_every: 500
  collapse_std: 0.05
probe:
  enabled: true
  epochs: 3
  batches_per_epoch: 100
  eval_batches: 16
