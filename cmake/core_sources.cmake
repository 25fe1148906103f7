# The torch-free libraries' sources, relative to the repository root: the main build and the clang build of
# test/fuzz/ (fuzzers, the cross-compiler draw check) compile the same lists.
set(PLDM_CORE_SOURCES
  src/common/config.cpp
  src/common/rng.cpp
  src/data/npz.cpp
  src/data/normalizer.cpp
  src/data/loader_config.cpp
  src/env/observation.cpp
  src/env/robot_sim.cpp
  src/eval/report.cpp
  src/eval/evaluator.cpp
  src/envs/registry.cpp
  src/methods/registry.cpp
  # Two-Rooms (envs/two_rooms/): simulator, datasets, loader, tasks
  src/envs/two_rooms/env.cpp
  src/envs/two_rooms/sim.cpp
  src/envs/two_rooms/dataset.cpp
  src/envs/two_rooms/generator.cpp
  src/envs/two_rooms/dataset_stats.cpp
  src/envs/two_rooms/loader.cpp
  src/envs/two_rooms/stream_dataset.cpp
  src/envs/two_rooms/tasks.cpp
  src/envs/two_rooms/chase.cpp
  # Diverse PointMaze's plain C++: layouts, trials, the fast renderer, datasets
  src/envs/point_maze/layout.cpp
  src/envs/point_maze/trials.cpp
  src/envs/point_maze/render.cpp
  src/envs/point_maze/dataset.cpp
)
# The MuJoCo environments: Diverse PointMaze's physics and OSMesa renderer (libOSMesa is dlopen'ed at run time), and
# Ant U-Maze's physics.
set(PLDM_MUJOCO_SOURCES
  src/envs/point_maze/env.cpp
  src/envs/point_maze/sim.cpp
  src/envs/point_maze/generator.cpp
  src/envs/point_maze/loader.cpp
  src/envs/point_maze/tasks.cpp
  # Ant U-Maze's MuJoCo model and batched environment
  src/envs/ant_umaze/model.cpp
  src/envs/ant_umaze/env.cpp
  src/envs/ant_umaze/dataset.cpp
  src/envs/ant_umaze/tasks.cpp
  src/envs/ant_umaze/sim.cpp
)
