# A small OOD trial config (config/point_maze/eval/ood_5maps.yaml, scaled down); train_5.yaml is written by the harness.
mode: ood
train_layouts: train_5.yaml
seed: 0
trials:
  candidates: 100
  min_dmin: 2
  max_dmin: 3
  layouts_per_group: 2
  trials_per_layout: 2
  min_block_distance: 3
  goal_attempts: 10
  include_train: true
  goal_margin: 0.25
generator:
  interior: 4
  max_attempts: 10000
