# HILP on Two-Rooms at CPU scale: HILP's objective (hilp_gcrl/src/agents/hilp.py, the skill-sampling fix on) with
# the paper's Two-Rooms settings (lr 3e-4, expectile 0.7, skill expectile 0.7).
# CPU-scale deviations from OGBench's defaults, stated beside every result: pldm's fast_cnn encoder instead of
# impala_small, MLPs 256 x 2 instead of 512 x 3, batch 256 instead of 1024, max_steps instead of 1M updates, the
# 300k-transition dataset of the fast PLDM model instead of 3M (docs/baselines.md), and the CPU recipe: a target
# rate tau 0.05 instead of 0.005 and 15000 updates (chosen on eval seed 42, docs/results.md#learning-curves).
# faithful/hilp.yaml has OGBench's scale.
name: hilp
env: two_rooms
method: hilp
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
  max_steps: 15000         # success still rises at 15000 (docs/results.md#learning-curves)
run:
  seed: 101
  threads: 1
  log_every: 500
  checkpoint_every: 3000
hilp:
  encoder: fast_cnn
  encoder_dim: 64
  hidden: 256
  depth: 2
  expectile: 0.7
  skill_expectile: 0.7
  tau: 0.05                # CPU recipe: targets that follow in ~20 updates, not ~200 (OGBench: 0.005)
