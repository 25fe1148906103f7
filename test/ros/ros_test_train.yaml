# The rostests' model: test/data/e2e_train.yaml (600 steps of the fast model, plans easy episodes to success)
# plus a small position probe, so the controller publishes a planned path and reports probe distances.
name: ros_test
env: two_rooms
data:
  generate: ../../config/two_rooms/datasets/good_quality.yaml
  transitions: 90000
loader:
  window: 16
  batch_size: 32
  seed: 0
model:
  encoder: fast_cnn
  predictor: mlp
  latent_dim: 32
  hidden: 128
  fast_channels: 32
optim:
  base_lr: 0.004
  epochs: 1
  extra_epoch: false
  max_steps: 600
run:
  seed: 3
  threads: 1
  log_every: 100
  checkpoint_every: 600
  normalizer_frames: 5000
probe:
  enabled: true
  epochs: 1
  batches_per_epoch: 60
  eval_batches: 4
