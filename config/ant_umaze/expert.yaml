# The Ant's directional expert: SAC on OGBench's online-ant-xy task (docs/envs/ant_umaze.md).
# Every sac: value is OGBench's (impls/agents/sac.py, data_gen_scripts/commands.sh for online-ant-xy-v0).
#   pldm_ant_expert train --config config/ant_umaze/expert.yaml --output runs/ant_expert   (--resume to continue)
seed: 0
checkpoint_every: 10000   # environment steps between checkpoints (about 4 minutes on one core)
log_every: 5000
eval_every: 50000         # a quick noise-free speed check (4 ants x 100 steps)
sac:
  lr: 1.0e-4
  batch_size: 256
  hidden: 256
  depth: 2
  discount: 0.99
  tau: 0.005
  target_entropy_multiplier: 0.5   # target entropy -4 for the 8 motors
  seed_steps: 10000
  train_steps: 400000
  train_interval: 1
  buffer_size: 1000000
