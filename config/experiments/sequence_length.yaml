# Paper Fig. "sequence length": episodes of 17, 33, 65 and 91 states (the paper calls them 16/32/64/90), same
# number of transitions. The paper gives this as a figure only; its text says PLDM degrades gracefully.
# CPU scale: the fast model, `max_steps` updates, 300k transitions, 3 seeds x 100 medium episodes.
name: sequence_length
knob: "episode length T"
train: ../two_rooms/train/fast.yaml
eval: ../two_rooms/eval/fast.yaml
seeds: [101, 102, 103]
episodes: 100
max_steps: 3000
transitions: 300000
points:
  - label: "17"
    train: {data: {generate: ../two_rooms/datasets/len17.yaml}}
  - label: "33"
    train: {data: {generate: ../two_rooms/datasets/len33.yaml}}
  - label: "65"
    train: {data: {generate: ../two_rooms/datasets/len65.yaml}}
  - label: "91"
    train: {data: {generate: ../two_rooms/datasets/good_quality.yaml}}
paper:
  "91": "97.8 +- 0.7"
