# The Ant controller rostest's model: the paper's encoder with a narrow 2-member predictor, 150 steps
# (train_ant_test_model.sh).
name: ant_ros_test
env: ant_umaze
data:
  dataset: dataset.npz   # the fixture generates it into the output folder's parent
loader:
  window: 9
  batch_size: 32
  normalize: false
model:
  encoder: ant_mlp
  predictor: ant_mlp
  action_dim: 8
  proprio_dim: 27
  hidden: 64
  ensemble: 2
loss:
  std: 26.2
  cov: 0.5
  sim_t: 8.1
  idm: 0.58
  vicreg_channels: 256
optim:
  base_lr: 0.004
  epochs: 1
  max_steps: 150
run:
  seed: 0
  threads: 1
  log_every: 50
  checkpoint_every: 150
probe:
  enabled: false
