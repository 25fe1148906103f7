# The Ant controller rostest's dataset: 60 episodes of 20 steps from the test expert (train_ant_test_model.sh).
env: ant_umaze
name: ant_ros_test
transitions: 1200
trajectory_length: 20
expert: expert.pt     # the fixture writes it beside a copy of this file
batch: 20
store_physics: false
