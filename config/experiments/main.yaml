# The main job: the CPU-fast default model (config/two_rooms/train/fast.yaml, data generation included) on
# good-quality data, 3 training seeds, each evaluated on 100 medium episodes with re-planning every step
# (config/two_rooms/eval/fast.yaml). Target: >= 97 % mean success; the paper's PLDM: 97.8 +- 0.7.
name: main
knob: "model"
train: ../two_rooms/train/fast.yaml
eval: ../two_rooms/eval/fast.yaml
seeds: [101, 102, 103]
episodes: 100
points:
  - {label: fast, x: 0}
paper:
  fast: "97.8 +- 0.7"
