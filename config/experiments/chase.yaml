# The chase (docs/chase.md): success (never within 1.4 px of the chaser in 100 steps) against the chaser's speed, for
# PLDM and HILP with their goal-reaching models trained on good-quality data (no training for the task), and the
# floors Zero and Random, which take no model. 100 episodes on eval seed 27182, which tuned nothing (eval seed 31337
# was looked at while the chase planner was chosen, docs/chase.md).
# The models are the goal-reaching comparison's (config/experiments/baselines.yaml, good quality): pass that sweep's
# method folders with --reuse and they are not trained again.
name: chase
knob: "chaser speed (px per step)"
methods:
  - {name: pldm, train: ../two_rooms/train/fast.yaml, eval: ../two_rooms/eval/chase.yaml}
  - {name: hilp, train: ../two_rooms/train/baselines/hilp.yaml, eval: ../two_rooms/eval/chase.yaml}
  - {name: zero, env: two_rooms, eval: ../two_rooms/eval/chase.yaml}
  - {name: random, env: two_rooms, eval: ../two_rooms/eval/chase.yaml}
seeds: [101, 102, 103]
episodes: 100
transitions: 300000
points:
  - {label: "0.5", eval: {eval: {chaser_speed: 0.5, seed: 27182}}}
  - {label: "1.0", eval: {eval: {chaser_speed: 1.0, seed: 27182}}}
  - {label: "1.5", eval: {eval: {chaser_speed: 1.5, seed: 27182}}}
  - {label: "2.0", eval: {eval: {chaser_speed: 2.0, seed: 27182}}}
