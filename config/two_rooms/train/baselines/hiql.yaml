# HIQL on Two-Rooms at CPU scale: OGBench's objective (impls/agents/hiql.py) with the paper's Two-Rooms settings
# (lr 3e-4, expectile 0.7, AWR temperature 3 at both levels, random-goal probability 0).
# CPU-scale deviations from OGBench's defaults, stated beside every result: pldm's fast_cnn encoder instead of
# impala_small, MLPs 256 x 2 instead of 512 x 3, batch 256 instead of 1024, max_steps instead of 1M updates, the
# 300k-transition dataset of the fast PLDM model instead of 3M (docs/baselines.md). faithful/hiql.yaml has
# OGBench's scale.
name: hiql
env: two_rooms
method: hiql
data:
  generate: ../../datasets/good_quality.yaml
  transitions: 300000
loader:
  batch_size: 256
  normalize: true          # the observations PLDM's fast model sees
optim:
  base_lr: 3.0e-4          # peak = base_lr * batch_size / 256 = 3e-4, OGBench's
  weight_decay: 0.0
  warmup_fraction: 0.0     # a constant LR, as OGBench's Adam
  final_lr_fraction: 1.0
  max_steps: 6000
run:
  seed: 101
  threads: 1
  log_every: 500
  checkpoint_every: 2000
hiql:
  encoder: fast_cnn
  encoder_dim: 64
  hidden: 256
  depth: 2
  expectile: 0.7
  low_alpha: 3.0
  high_alpha: 3.0
  actor_p_randomgoal: 0.0
  low_actor_rep_grad: true   # OGBench's setting for pixel observations: the low actor also trains phi
