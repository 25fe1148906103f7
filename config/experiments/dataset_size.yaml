# Paper Fig. "dataset size": good-quality data from 634 to 3M transitions (figure only; the text says PLDM and GCIQL
# get "almost 80 %" with a few thousand transitions). The dataset size is the knob, so no `transitions` override.
# CPU scale: the fast model, `max_steps` updates at every size (the reference trains more epochs on small sets),
# 3 seeds x 100 medium episodes. Each point sets `transitions: 0` (= the generator file's own size): the base
# fast.yaml fixes 300k, which would otherwise make every point the same dataset. The reference's 1269 and 1.5M sets
# (../two_rooms/datasets/size_1269.yaml, size_1500k.yaml) are left out: a point costs about 20-30 minutes on 2 CPU
# cores (3 seeds x 4-7 min of training and 2-3 min of evaluation), so the sweep's 6 points take 2-3 hours.
name: dataset_size
knob: "transitions"
log_x: true
train: ../two_rooms/train/fast.yaml
eval: ../two_rooms/eval/fast.yaml
seeds: [101, 102, 103]
episodes: 100
max_steps: 3000
points:
  - {label: "634", train: {data: {generate: ../two_rooms/datasets/size_634.yaml, transitions: 0}}}
  - {label: "5078", train: {data: {generate: ../two_rooms/datasets/size_5078.yaml, transitions: 0}}}
  - {label: "20312", train: {data: {generate: ../two_rooms/datasets/size_20312.yaml, transitions: 0}}}
  - {label: "81250", train: {data: {generate: ../two_rooms/datasets/size_81250.yaml, transitions: 0}}}
  - {label: "325000", train: {data: {generate: ../two_rooms/datasets/size_325k.yaml, transitions: 0}}}
  - {label: "3000000", train: {data: {generate: ../two_rooms/datasets/good_quality.yaml, transitions: 0}}}
paper:
  "3000000": "97.8 +- 0.7"
