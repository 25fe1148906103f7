# GCIQL on Ant U-Maze at trajectory length 100, CPU scale: OGBench's objective (impls/agents/gciql.py) with the
# paper's Ant settings for lengths 25 to 100 (lr 3e-5, expectile 0.9, BC coefficient 0.15, random-goal probability
# 0.15, read as the actor's random-goal share). CPU-scale deviations from OGBench's defaults, stated beside every
# result: MLPs 256 x 2 instead of 512 x 3, batch 256 instead of 1024, max_steps instead of 1M updates, 1M transitions
# instead of 5M (docs/baselines.md, docs/envs/ant_umaze.md).
name: gciql_ant_L100
env: ant_umaze
method: gciql
data:
  generate: ../../datasets/explore_L100.yaml
  transitions: 1000000     # the first 10,000 episodes of the 5M set's protocol (same draws)
loader:
  batch_size: 256
  normalize: false         # the raw 29-d state, as OGBench's agents read it
optim:
  base_lr: 3.0e-5          # peak = base_lr * batch_size / 256
  weight_decay: 0.0
  warmup_fraction: 0.0     # a constant LR, as OGBench's Adam
  final_lr_fraction: 1.0
  max_steps: 60000
run:
  seed: 101
  threads: 1
  log_every: 500
  checkpoint_every: 5000
gciql:
  encoder: none
  hidden: 256
  depth: 2
  expectile: 0.9
  alpha: 0.15
  actor_p_trajgoal: 0.85
  actor_p_randomgoal: 0.15
