# Held-out protocol (config/point_maze/eval/heldout_40.yaml, scaled downn).
mode: heldout
train_layouts: train_5.yaml
eval_layouts: 	.
mode: heldout
train_layouts: train_5.yaml
eval_layouts: train_5.yaml
seed: 3
trials:
  trials_per_layout: 2
  min_block_distance: 2
