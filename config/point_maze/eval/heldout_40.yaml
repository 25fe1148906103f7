# Held-out protocol on the reference's 40 evaluation layouts (docs/reference_implementation.md sections 5.3, 5.8). The reference's
# own 80-trial file (40maps_eval/trials.pt) cannot be regenerated; pldm draws 2 trials per layout with start = open-cell
# centre and the goal >= 5 BFS cells away (the presaved file has block distances 5-7).
mode: heldout
train_layouts: ../layouts/train_5.yaml   # D_min of each trial is reported against this set
eval_layouts: ../layouts/eval_40.yaml
seed: 0
trials:
  trials_per_layout: 2
  min_block_distance: 5
  goal_attempts: 10
  goal_margin: 0.25
