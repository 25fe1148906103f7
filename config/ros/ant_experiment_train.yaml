# ant_experiment.launch's default model when no checkpoint is given: the paper's Ant model (ant_mlp, 5 predictors)
# on a CPU-scale explore set of 100k transitions at trajectory length 100, generated with the shipped expert.
name: ant_experiment
env: ant_umaze
data:
  generate: ../ant_umaze/datasets/explore_L100.yaml
  transitions: 100000
eval_config: ../ant_umaze/eval/paper.yaml
loader:
  window: 17
  batch_size: 64
  seed: 0
  normalize: false
model:
  encoder: ant_mlp
  predictor: ant_mlp
  action_dim: 8
  proprio_dim: 27
  hidden: 256
  ensemble: 5
loss:
  std: 26.2
  cov: 0.5
  sim_t: 8.1
  idm: 0.58
  vicreg_channels: 256
optim:
  base_lr: 0.003
  epochs: 1
run:
  seed: 0
  threads: 1
  log_every: 100
  checkpoint_every: 500
probe:
  enabled: true
  epochs: 2
  batches_per_epoch: 50
  eval_batches: 8
