# Two-Rooms, dataset size 1.5M: the paper's PLDM (IMPALA-small encoder + 1-layer GRU-512, 2,218,672 parameters).
# Coefficients are the reference YAML's (pldm/configs/wall/icml/ds_1500k.yaml), which win where the paper differs.
# Paper's table (LR, alpha, beta, delta): 0.0010, 4.0, 6.9, 0.75. The paper says omega = 0 for Two-Rooms; the YAML's IDM
# head is frozen at its random init, so it only regularises the encoder (ablation: no effect).
# Full scale needs a GPU (~119k steps for seqlen90_3M); on CPU use --max-steps N for a reduced-scale run.
name: ds_1500k
env: two_rooms
data:
  generate: ../datasets/size_1500k.yaml
loader:
  window: 16
  batch_size: 64
  seed: 0
  normalize: true
model:
  encoder: impala
  predictor: gru
  latent_dim: 512
  ensemble: 1            # the paper's table says K = 5, but its parameter count is that of K = 1
  tie_ln: true
loss:
  sim: 1.0
  std: 3.9843
  cov: 6.9238
  std_t: 0.24535
  cov_t: 0.0
  sim_t: 0.74242
  idm: 1.072
  var_cov_all_steps: false
  idm_trained: false
  reduction: mean
optim:
  base_lr: 0.001
  weight_decay: 1.0e-6
  warmup_fraction: 0.1
  epochs: 3
  extra_epoch: true      # the reference's loop runs epochs + 1 epochs
run:
  seed: 101
  threads: 2
  log_every: 100
  checkpoint_every: 1000
probe:
  enabled: true
  epochs: 20
  batches_per_epoch: 156
