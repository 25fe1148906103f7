# The experiment launch's default model when no checkpoint exists: the fast model at reduced scale
# (test/data/e2e_train.yaml plus a probe), about a minute on one core. For the full fast model use
# config/two_rooms/train/fast.yaml (about 5 minutes).
name: ros_experiment
env: two_rooms
data:
  generate: ../two_rooms/datasets/good_quality.yaml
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
  log_every: 50
  checkpoint_every: 600
  normalizer_frames: 5000
probe:
  enabled: true
  epochs: 1
  batches_per_epoch: 60
  eval_batches: 4
