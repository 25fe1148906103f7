# Paper Fig. "data quality": the fraction of good-quality (non-random) trajectories, the rest uniform random
# (figure only; PLDM, GCIQL and HILP are the most robust to random data).
# CPU scale: the fast model, `max_steps` updates, 300k transitions, 3 seeds x 100 medium episodes.
name: non_random
knob: "non-random fraction"
log_x: true
train: ../two_rooms/train/fast.yaml
eval: ../two_rooms/eval/fast.yaml
seeds: [101, 102, 103]
episodes: 100
max_steps: 3000
transitions: 300000
points:
  - {label: "0", x: 0.0001, train: {data: {generate: ../two_rooms/datasets/random.yaml}}}   # drawn at 1e-4 (log axis)
  - {label: "0.001", train: {data: {generate: ../two_rooms/datasets/non_random_0d001.yaml}}}
  - {label: "0.01", train: {data: {generate: ../two_rooms/datasets/non_random_0d01.yaml}}}
  - {label: "0.02", train: {data: {generate: ../two_rooms/datasets/non_random_0d02.yaml}}}
  - {label: "0.04", train: {data: {generate: ../two_rooms/datasets/non_random_0d04.yaml}}}
  - {label: "0.08", train: {data: {generate: ../two_rooms/datasets/non_random_0d08.yaml}}}
  - {label: "0.16", train: {data: {generate: ../two_rooms/datasets/non_random_0d16.yaml}}}
  - {label: "1", train: {data: {generate: ../two_rooms/datasets/good_quality.yaml}}}
paper:
  "1": "97.8 +- 0.7"
