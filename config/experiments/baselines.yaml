# The paper's comparison on Two-Rooms (Tab. 1): PLDM and the five goal-conditioned baselines on good-quality data and
# on data with no door-passing trajectories (wc 0 %), 3 training seeds, 100 medium episodes on the held-out eval
# seed 31337, which tuned nothing. CPU scale, stated beside every number in docs/results.md: PLDM is the fast model
# (3000 updates); each baseline runs its config's step budget (config/two_rooms/train/baselines/, docs/baselines.md);
# every method trains on the same 300k-transition datasets and is evaluated on the same trials.
name: baselines
knob: "training data"
methods:
  - {name: pldm, train: ../two_rooms/train/fast.yaml, eval: ../two_rooms/eval/fast.yaml}
  - {name: gcbc, train: ../two_rooms/train/baselines/gcbc.yaml, eval: ../two_rooms/eval/fast.yaml}
  - {name: gciql, train: ../two_rooms/train/baselines/gciql.yaml, eval: ../two_rooms/eval/fast.yaml}
  - {name: hiql, train: ../two_rooms/train/baselines/hiql.yaml, eval: ../two_rooms/eval/fast.yaml}
  - {name: crl, train: ../two_rooms/train/baselines/crl.yaml, eval: ../two_rooms/eval/fast.yaml}
  - {name: hilp, train: ../two_rooms/train/baselines/hilp.yaml, eval: ../two_rooms/eval/fast.yaml}
seeds: [101, 102, 103]
episodes: 100
transitions: 300000
points:
  - label: good quality
    train: {data: {generate: ../two_rooms/datasets/good_quality.yaml}}
    eval: {eval: {seed: 31337}}
  - label: no door passing
    train: {data: {generate: ../two_rooms/datasets/wc0.yaml}}
    eval: {eval: {seed: 31337}}
    methods:   # the paper's GCIQL settings for every dataset but good quality and size 634
      gciql: {train: {gciql: {alpha: 0.003, actor_p_randomgoal: 0.3, actor_p_trajgoal: 0.7}}}
paper:
  good quality: "CRL 89.3, GCBC 86.0, GCIQL 98.0, HILP 100, HIQL 96.4, PLDM 97.8"
  no door passing: "CRL 14.7, GCBC 8.4, GCIQL 99.6, HILP 100, HIQL 26.3, PLDM 34.4"
