# maze_experiment.launch's model when no checkpoint exists: a short CPU training of the fast maze model, about
# 2 minutes on 2 shared cores (the recipe of the maze rostest's model, test/ros/maze_test_train.yaml: 2500 steps of
# batch 32 x 10 frames with std_t 8 and learning rate 0.008, so that the latent leaves the variance-over-time plateau
# within this budget). It generates maze_5maps_cpu (100k transitions on the 5 training layouts) first. It reaches
# easy goals, not the full protocol: for the model of docs/envs/point_maze.md (83.8 % on held-out layouts) pass
# train_config:=$(rospack find pldm)/config/point_maze/train/fast_5maps.yaml (about 18 minutes).
name: maze_ros_experiment
env: point_maze
data:
  generate: ../point_maze/datasets/maze_5maps_cpu.yaml
loader:
  window: 10
  batch_size: 32
  seed: 0
  normalize: false
model:
  encoder: maze_cnn
  predictor: mlp
  input_channels: 3
  image_size: 64
  action_dim: 2
  proprio_dim: 2
  latent_dim: 32
  hidden: 128
  fast_channels: 32
  ensemble: 1
  tie_ln: true
loss:
  sim: 1.0
  std: 35.026
  cov: 11.925
  std_t: 8.0          # fast_5maps: 2.9199 (see above)
  cov_t: 0.0
  sim_t: 0.10193
  idm: 5.3964
  propio: 1.4108
  vicreg_channels: 32
  var_cov_all_steps: false
  idm_trained: false
  reduction: mean
optim:
  base_lr: 0.008      # fast_5maps: 0.004
  weight_decay: 1.0e-6
  warmup_fraction: 0.1
  epochs: 1
  extra_epoch: false
  max_steps: 2500
run:
  seed: 246
  threads: 1
  log_every: 100
  checkpoint_every: 2500
  collapse_std: 0.05
  channels_last: true
probe:
  enabled: true
  epochs: 1
  batches_per_epoch: 50
  eval_batches: 4
