# The Ant controller rostest's expert: a few hundred SAC steps of a small network (it does not walk; the test checks
# the plumbing, not the gait). test/ros/train_ant_test_model.sh.
seed: 0
checkpoint_every: 400
log_every: 400
eval_every: 0
sac:
  hidden: 32
  batch_size: 32
  seed_steps: 200
  train_steps: 400
