# Paper Tab. "planning time": success and time per episode when re-planning every 1, 4, 16 and 32 steps (the paper:
# 25 episodes, normalised success 1.00 / 0.95 / 0.90 / 0.62, 16.0 / 4.8 / 2.6 / 2.2 s per episode on a GPU).
# The fast default model, 1 training seed, 100 medium episodes per interval.
name: replan_interval
knob: "re-plan every (steps)"
log_x: true
train: ../two_rooms/train/fast.yaml
eval: ../two_rooms/eval/fast.yaml
seeds: [101]
episodes: 100
points:
  - {label: "1", eval: {eval: {replan_every: 1}}}
  - {label: "4", eval: {eval: {replan_every: 4}}}
  - {label: "16", eval: {eval: {replan_every: 16}}}
  - {label: "32", eval: {eval: {replan_every: 32}}}
