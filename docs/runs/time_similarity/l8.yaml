name: l8
env: two_rooms
data:
  generate: ../../../config/two_rooms/datasets/good_quality.yaml
  transitions: 300000
loader:
  window: 16
  batch_size: 64
  seed: 0
model:
  encoder: fast_cnn
  predictor: mlp
  latent_dim: 8
  hidden: 128
  fast_channels: 32
optim:
  base_lr: 0.004
  epochs: 1
  extra_epoch: false
  max_steps: 1500
run:
  seed: 3
  threads: 1
  log_every: 500
  checkpoint_every: 1500
  normalizer_frames: 5000
probe:
  enabled: false
loss:
  sim_t: 0.74242
