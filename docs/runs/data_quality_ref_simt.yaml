# Diagnostic: the data_quality sweep with the reference's time-similarity coefficient (0.74242) instead of ours (30).
name: data_quality_ref_simt
knob: "training data (sim_t 0.74242)"
train: ../../config/two_rooms/train/fast.yaml
eval: ../../config/two_rooms/eval/fast.yaml
seeds: [101]
episodes: 100
max_steps: 3000
transitions: 300000
points:
  - label: good quality
    train: {data: {generate: ../../config/two_rooms/datasets/good_quality.yaml}, loss: {sim_t: 0.74242}}
  - label: no door passing
    train: {data: {generate: ../../config/two_rooms/datasets/wc0.yaml}, loss: {sim_t: 0.74242}}
