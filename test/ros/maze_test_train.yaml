# The maze rostest's model (trained by the pldm_ros_maze_test_model ctest fixture on every run, ~2 min on 2 shared
# cores): config/point_maze/train/fast_5maps.yaml on the same 100k-transition 5-layout data, shortened to 2500 steps
# of batch 32 x 10 frames (the fast config: 6000 of 64 x 15). At this length the latent does not leave the
# variance-over-time plateau with the fast config's std_t 2.92 (measured: std_t loss 0.98 after 2500 steps); a
# larger std_t (8) and learning rate (0.008) make it move within the first few hundred steps. Measured on easy goals
# of the held-out layout eval_40 #4 (56 trials 2-3 cells apart, pldm_eval, 300 samples, horizon 40): 64 %
# reached; the same run after 1 step: 40 %.
name: maze_ros_test
env: point_maze
data:
  generate: ../../config/point_maze/datasets/maze_5maps_cpu.yaml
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
  log_every: 500
  checkpoint_every: 2500
  collapse_std: 0.05
  channels_last: true
probe:
  enabled: true
  epochs: 1
  batches_per_epoch: 50
  eval_batches: 4
