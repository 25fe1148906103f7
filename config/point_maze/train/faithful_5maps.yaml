# The paper's Diverse-PointMaze model (docs/reference_implementation.md sections 5.6, 5.7; reference config
# pldm/configs/diverse_maze/icml/small_diverse_5maps.yaml): MeNet6 encoder (33,296 parameters) with the velocity as 2
# planes, the residual conv predictor (20,370 parameters), identity normalisation, the maze loss coefficients.
# On 2 CPU cores one step costs 6-9 s (docs/envs/point_maze.md), so the full schedule (10 + 1 epochs of the 1M set,
# ~85k steps) is out of reach: run it with --max-steps for a reduced-scale run and say so beside its numbers.
name: faithful_5maps
env: point_maze
data:
  generate: ../datasets/maze_5maps.yaml   # 1M transitions (paper); generated into <output>/dataset.npz on first use
loader:
  window: 15          # reference n_steps 15 (paper says H = 16); 86 windows per 101-frame episode
  batch_size: 128     # reference
  seed: 0
  normalize: false    # the maze's identity normaliser (raw pixels, velocities, actions; reference 9.13)
model:
  encoder: menet6
  predictor: conv
  input_channels: 3
  image_size: 64
  action_dim: 2
  proprio_dim: 2      # velocity broadcast to 2 planes -> 18 x 26 x 26 latents
  ensemble: 1
loss:
  sim: 1.0
  std: 35.026         # alpha (paper 35.0)
  cov: 11.925         # beta (paper 12.0)
  std_t: 2.9199       # not in the paper
  cov_t: 0.0
  sim_t: 0.10193      # delta (paper 0.1)
  idm: 5.3964         # omega (paper 5.4), conv IDM head, frozen random init as in the reference
  propio: 1.4108      # predicted vs encoded velocity planes (not in the paper)
  vicreg_channels: 16 # VICReg on the 16 observation channels (10,816 dims)
  var_cov_all_steps: false
  idm_trained: false
  reduction: mean
optim:
  base_lr: 0.041037   # peak 0.0205 after the batch/256 scaling (paper 0.04)
  weight_decay: 1.0e-6
  warmup_fraction: 0.1
  epochs: 10          # reference 10 (+1 extra epoch); paper says 5
  extra_epoch: true
  max_steps: 0
run:
  seed: 246           # reference
  threads: 1
  log_every: 20
  checkpoint_every: 200
  collapse_std: 0.01
  channels_last: true
probe:
  enabled: true
  epochs: 2
  batches_per_epoch: 50
  eval_batches: 8
