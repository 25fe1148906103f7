# A tiny, fast training config for the tests (fast model, small batch, a few hundred steps).
name: tiny
env: two_rooms
data:
  generate: ../../config/two_rooms/datasets/good_quality.yaml
  transitions: 18000
loader:
  window: 8
  batch_size: 16
  seed: 0
model:
  encoder: fast_cnn
  predictor: mlp
  latent_dim: 16
  hidden: 64
  fast_channels: 16
optim:
  base_lr: 0.003
  epochs: 1
  extra_epoch: false
  max_steps: 240
run:
  seed: 7
  threads: 1
  log_every: 40
  checkpoint_every: 40
  normalizer_frames: 2000
probe:
  enabled: false
