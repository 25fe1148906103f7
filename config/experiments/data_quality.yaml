# Paper Tab. 1 / Fig. 3: good-quality data against data with no door-passing trajectories (wc 0 %).
# CPU scale (stated beside every number in docs/experiments.md): the fast model, `max_steps` updates instead of the
# reference's ~119k, 300k transitions instead of 3M, 3 training seeds, 100 medium episodes each.
name: data_quality
knob: "training data"
train: ../two_rooms/train/fast.yaml
eval: ../two_rooms/eval/fast.yaml
seeds: [101, 102, 103]
episodes: 100
max_steps: 3000
transitions: 300000
points:
  - label: good quality
    train: {data: {generate: ../two_rooms/datasets/good_quality.yaml}}
  - label: no door passing
    train: {data: {generate: ../two_rooms/datasets/wc0.yaml}}
paper:
  good quality: "97.8 +- 0.7"
  no door passing: "34.4 +- 2.7"
