# HIQL on Two-Rooms at OGBench's scale (for GPU users): impala_small encoders, MLPs 512 x 3, batch 1024, 1M
# updates, the paper's 3M-transition good-quality dataset, and the paper's Two-Rooms settings (docs/baselines.md).
# On 2 CPU cores an update takes seconds; the CPU-scale config is ../hiql.yaml.
name: hiql_faithful
env: two_rooms
method: hiql
data:
  generate: ../../../datasets/good_quality.yaml
loader:
  batch_size: 1024
  normalize: true
optim:
  base_lr: 7.5e-5          # peak = base_lr * batch_size / 256 = 3e-4, OGBench's
  weight_decay: 0.0
  warmup_fraction: 0.0     # a constant LR, as OGBench's Adam
  final_lr_fraction: 1.0
  max_steps: 1000000
run:
  seed: 101
  threads: 1
  device: cpu              # cuda with a CUDA build of libtorch
  log_every: 1000
  checkpoint_every: 10000
hiql:
  encoder: impala_small
  hidden: 512
  depth: 3
  expectile: 0.7
  low_alpha: 3.0
  high_alpha: 3.0
  actor_p_randomgoal: 0.0
  low_actor_rep_grad: true   # OGBench's setting for pixel observations
