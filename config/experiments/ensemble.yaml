# Paper Fig. "uncertainty": an ensemble of K predictors sharing one encoder, with the uncertainty cost
# beta * sum_t gamma^t sum_j Var_k z on or off (paper Two-Rooms: K = 5, beta = 1e-4, gamma = 0.9).
# CPU scale: the fast model, `max_steps` updates, 300k transitions, 3 seeds x 100 medium episodes.
name: ensemble
knob: "predictors K, uncertainty weight beta"
train: ../two_rooms/train/fast.yaml
eval: ../two_rooms/eval/fast.yaml
seeds: [101, 102, 103]
episodes: 100
max_steps: 3000
transitions: 300000
points:
  - {label: "K=1", x: 0, train: {model: {ensemble: 1}}}
  - {label: "K=5, beta=0", x: 1, train: {model: {ensemble: 5}}, eval: {planner: {costs: [{type: goal}, {type: uncertainty, weight: 0.0}]}}}
  - {label: "K=5, beta=1e-4", x: 2, train: {model: {ensemble: 5}}, eval: {planner: {costs: [{type: goal}, {type: uncertainty, weight: 1.0e-4}]}}}
