# The paper's Ant U-Maze set at trajectory length 50: 5M transitions, 100000 fresh episodes of 50 steps.
# OGBench's explore protocol (data_gen_scripts/generate_locomaze.py): docs/envs/ant_umaze.md#the-explore-dataset.
#   pldm_generate --config config/ant_umaze/datasets/explore_L50.yaml --output data/ant_explore_L50.npz
env: ant_umaze
name: ant_explore_L50
transitions: 5000000
trajectory_length: 50
noise: 1.0              # N(0, 1) added to the expert's action, then clipped to [-1, 1]
direction_every: 10     # a new random direction every 10 steps
seed: 0
expert: ../expert/expert.pt   # relative to this file: the shipped directional expert (pldm_ant_expert train makes another)
batch: 64               # ants stepped together, one expert forward pass per step (part of the data: see the docs)
store_physics: true     # qpos and qvel too, as OGBench's locomotion sets
