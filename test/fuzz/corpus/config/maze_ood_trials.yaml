# OOD protocol (docs/reference_implementation.md section 5.9, reference generate_ood_trials.py): 1000 candidate layouts from the training
# generator, 5 layouts per D_min = 1..8 from the 5 training layouts, 4 trials each, plus 4 trials on each training layout.
mode: ood
train_layouts: ../layouts/train_5.yaml
seed: 0
trials:
  candidates: 1000          # candidate layouts drawn (reference 1000)
  min_dmin: 1               # groups D_min = 1..8 (Levenshtein on the 6x6 key strings, min over the training set)
  max_dmin: 8
  layouts_per_group: 5
  trials_per_layout: 4      # reference files: 4 (the paper says 5)
  min_block_distance: 5     # goal cell >= 5 BFS steps from the start cell
  goal_attempts: 10         # reference: 10 tries, then the last draw
  include_train: true       # also the "train" group (D_min = 0)
  goal_margin: 0.25         # goal uniform in the goal cell shrunk by a quarter cell per side
generator:                  # the reference's layout generator (5.2)
  interior: 4
  open_probability: 0.5
  crowding_passes: 2
  max_open_neighbours: 6
  min_open_fraction: 0.5
  max_open_fraction: 0.75
  max_path_len: 8
  max_attempts: 1000000
