# The policy rostest's model: a small GCIQL (the baselines' objective, config/two_rooms/train/baselines/gciql.yaml,
# at a test's scale), trained by the pldm_ros_policy_model ctest fixture; it reaches easy goals in pldm_eval.
name: ros_policy_test
env: two_rooms
method: gciql
data:
  generate: ../../config/two_rooms/datasets/good_quality.yaml
  transitions: 90000
loader:
  batch_size: 64
  normalize: true
optim:
  base_lr: 1.0e-3
  weight_decay: 0.0
  warmup_fraction: 0.0
  final_lr_fraction: 1.0
  max_steps: 3000
run:
  seed: 3
  threads: 1
  log_every: 500
  checkpoint_every: 3000
  normalizer_frames: 5000
gciql:
  encoder: fast_cnn
  encoder_dim: 32
  fast_channels: 16
  hidden: 128
  depth: 2
  expectile: 0.7
  alpha: 0.3
