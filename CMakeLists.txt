cmake_minimum_required(VERSION 3.16)
project(pldm CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
add_compile_options(-Wall -Wextra -Wno-unused-parameter)
# Sanitizers for every target, e.g. -DPLDM_SANITIZE=address,undefined (`scripts/test.sh --sanitize`). A finding
# aborts the process, so a test under a sanitizer fails on it.
set(PLDM_SANITIZE "" CACHE STRING "sanitizers for every target (-fsanitize=<list>), e.g. address,undefined; empty: none")
if(PLDM_SANITIZE)
  add_compile_options(-fsanitize=${PLDM_SANITIZE} -fno-sanitize-recover=all -fno-omit-frame-pointer)
  add_link_options(-fsanitize=${PLDM_SANITIZE})
endif()

# ROS 1 Python tools only exist for Debian's interpreter; never let pyenv's python3 configure catkin.
if(NOT PYTHON_EXECUTABLE)
  set(PYTHON_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "Python used by catkin")
endif()
set(Python3_EXECUTABLE ${PYTHON_EXECUTABLE} CACHE FILEPATH "Python used by ament/pluginlib")

# rosrun ignores every file under <package>/build/, so an in-repo `cmake -B build` puts its devel space at
# <repo>/devel instead (catkin_make and colcon builds are unaffected).
if(NOT DEFINED CATKIN_DEVEL_PREFIX AND CMAKE_BINARY_DIR STREQUAL "${CMAKE_SOURCE_DIR}/build")
  set(CATKIN_DEVEL_PREFIX "${CMAKE_SOURCE_DIR}/devel")
endif()
find_package(catkin REQUIRED)
find_package(Eigen3 REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(fmt REQUIRED)
find_package(spdlog REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(CLI11 REQUIRED)
# libzip's CMake config demands its command-line tools; pkg-config needs only the library.
find_package(PkgConfig REQUIRED)
pkg_check_modules(LIBZIP REQUIRED IMPORTED_TARGET libzip)
find_package(Torch REQUIRED)

# ROS layer: messages, services, actions, dynamic_reconfigure (must come before catkin_package).
include(cmake/ros_interfaces.cmake)

catkin_package(
  INCLUDE_DIRS include
  LIBRARIES pldm_core pldm_runtime pldm_learning pldm_mujoco pldm_maze_learning pldm_ant_learning pldm_builtins
  CATKIN_DEPENDS ${PLDM_ROS_CATKIN_DEPENDS}
)

# ---------------------------------------------------------------------------------------------------------------
# Core library: ROS-free and torch-free (environments, datasets, loaders).
include(cmake/core_sources.cmake)
add_library(pldm_core ${PLDM_CORE_SOURCES})
target_include_directories(pldm_core PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:include>)
target_link_libraries(pldm_core PUBLIC Eigen3::Eigen yaml-cpp fmt::fmt nlohmann_json::nlohmann_json
  PRIVATE PkgConfig::LIBZIP)

# libtorch process set-up (allocator, threads, BLAS check). Kept apart so that torch stays out of most TUs.
add_library(pldm_runtime src/runtime/torch_runtime.cpp)
target_include_directories(pldm_runtime PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:include>)
target_link_libraries(pldm_runtime PUBLIC ${TORCH_LIBRARIES} fmt::fmt PRIVATE ${CMAKE_DL_LIBS})

# World models, losses and training (libtorch).
add_library(pldm_learning
  src/model/world_model.cpp
  src/model/encoders.cpp
  src/model/predictors.cpp
  src/model/losses.cpp
  src/plan/costs.cpp
  src/plan/mppi_planner.cpp
  src/plan/mpc_agent.cpp
  src/plan/mpc_env.cpp
  src/control/mpc_controller.cpp
  src/train/checkpoint.cpp
  src/train/trainer.cpp
  src/train/probe.cpp
  src/train/distributed.cpp
  src/eval/episode_tracker.cpp
  src/eval/checkpoint_eval.cpp
  src/eval/experiment.cpp
  src/methods/pldm/pldm_agent.cpp
  src/methods/pldm/pldm_learner.cpp
  # The goal-conditioned baselines: shared machinery, then one folder per method
  src/plan/model_input.cpp
  src/methods/gcrl/goal_sampler.cpp
  src/methods/gcrl/networks.cpp
  src/methods/gcrl/method.cpp
  src/methods/gcbc/gcbc.cpp
  src/methods/gciql/gciql.cpp
  src/methods/hiql/hiql.cpp
  src/methods/crl/crl.cpp
  src/methods/hilp/hilp.cpp
  src/methods/scripted/scripted.cpp
  # Two-Rooms' registry entry, training data, controller conventions and PLDM evaluation
  src/envs/two_rooms/entry.cpp
  src/envs/two_rooms/data_source.cpp
  src/envs/two_rooms/io.cpp
  src/envs/two_rooms/eval.cpp
)
target_include_directories(pldm_learning PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:include>)
target_link_libraries(pldm_learning PUBLIC pldm_core pldm_runtime ${TORCH_LIBRARIES} PRIVATE spdlog::spdlog)
# Data-parallel training over c10d's Gloo backend (src/train/distributed.cpp). Without libgloo the build goes on and
# pldm_train refuses a multi-process launch with a message saying what to install.
find_library(PLDM_GLOO_LIBRARY gloo)
find_path(PLDM_GLOO_INCLUDE gloo/algorithm.h)
if(PLDM_GLOO_LIBRARY AND PLDM_GLOO_INCLUDE)
  set_source_files_properties(src/train/distributed.cpp PROPERTIES COMPILE_DEFINITIONS "PLDM_HAVE_GLOO;USE_C10D_GLOO"
                              SKIP_PRECOMPILE_HEADERS ON)
  target_link_libraries(pldm_learning PRIVATE ${PLDM_GLOO_LIBRARY})
else()
  message(WARNING "libgloo-dev not found: pldm_train builds without data-parallel training")
endif()
target_precompile_headers(pldm_learning PRIVATE <torch/torch.h>)

# ---------------------------------------------------------------------------------------------------------------
# Command-line tools (`rosrun pldm <tool>` after sourcing the devel space).
foreach(tool pldm_dataset_stats)
  add_executable(${tool} src/tools/${tool}.cpp)
  target_link_libraries(${tool} PRIVATE pldm_core CLI11::CLI11)
  set_target_properties(${tool} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CATKIN_DEVEL_PREFIX}/${CATKIN_PACKAGE_BIN_DESTINATION})
endforeach()
foreach(tool pldm_generate pldm_train pldm_eval pldm_latent_map pldm_experiment)
  add_executable(${tool} src/tools/${tool}.cpp)
  target_link_libraries(${tool} PRIVATE pldm_learning CLI11::CLI11)
  set_target_properties(${tool} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CATKIN_DEVEL_PREFIX}/${CATKIN_PACKAGE_BIN_DESTINATION})
endforeach()
target_sources(pldm_experiment PRIVATE src/tools/sweep_backends.cpp)  # its local-jobs and Slurm backends
add_executable(pldm_runtime_info src/tools/pldm_runtime_info.cpp)
target_link_libraries(pldm_runtime_info PRIVATE pldm_runtime CLI11::CLI11)
set_target_properties(pldm_runtime_info PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CATKIN_DEVEL_PREFIX}/${CATKIN_PACKAGE_BIN_DESTINATION})

# Python tools get a pldm_ name without .py, so `rosrun pldm pldm_plot` does not also match scripts/.
install(PROGRAMS scripts/pldm_plot.py DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION} RENAME pldm_plot)
configure_file(scripts/pldm_plot.py ${CATKIN_DEVEL_PREFIX}/${CATKIN_PACKAGE_BIN_DESTINATION}/pldm_plot COPYONLY)

# ---------------------------------------------------------------------------------------------------------------
# Benchmarks (machine-readable: run with --benchmark_format=json).
find_package(benchmark QUIET)
if(benchmark_FOUND)
  add_executable(pldm_bench_data bench/bench_data.cpp)
  target_link_libraries(pldm_bench_data PRIVATE pldm_core benchmark::benchmark)
  add_executable(pldm_bench_train bench/bench_train.cpp)
  target_link_libraries(pldm_bench_train PRIVATE pldm_learning benchmark::benchmark)
  target_compile_definitions(pldm_bench_train PRIVATE PLDM_SOURCE_DIR="${CMAKE_CURRENT_SOURCE_DIR}")
  set_target_properties(pldm_bench_data pldm_bench_train PROPERTIES
    RUNTIME_OUTPUT_DIRECTORY ${CATKIN_DEVEL_PREFIX}/${CATKIN_PACKAGE_BIN_DESTINATION})
endif()

# ---------------------------------------------------------------------------------------------------------------
# A gtest suite of every test/<dir>/*.cpp, run from the repository root; PLDM_SOURCE_DIR and PLDM_BIN_DIR tell it
# where the configs and the tools are, test/core/ holds the shared test helpers. TORCH_PCH: torch/torch.h
# precompiled. DEPENDS: the tools it runs.
function(pldm_add_gtest name dir)
  cmake_parse_arguments(T "TORCH_PCH" "" "LIBS;DEPENDS" ${ARGN})
  file(GLOB sources CONFIGURE_DEPENDS test/${dir}/*.cpp)
  catkin_add_gtest(${name} ${sources} WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(${name} ${T_LIBS} gtest_main)
  target_include_directories(${name} PRIVATE test/core)
  target_compile_definitions(${name} PRIVATE PLDM_SOURCE_DIR="${CMAKE_CURRENT_SOURCE_DIR}"
    PLDM_BIN_DIR="${CATKIN_DEVEL_PREFIX}/${CATKIN_PACKAGE_BIN_DESTINATION}")
  if(T_TORCH_PCH)
    target_precompile_headers(${name} PRIVATE <torch/torch.h>)
  endif()
  if(T_DEPENDS)
    add_dependencies(${name} ${T_DEPENDS})
  endif()
endfunction()

if(CATKIN_ENABLE_TESTING)
  pldm_add_gtest(test_core core LIBS pldm_core DEPENDS pldm_generate pldm_dataset_stats)

  pldm_add_gtest(test_learning learning LIBS pldm_learning DEPENDS pldm_train pldm_latent_map pldm_experiment TORCH_PCH)

  # A tiny sweep through a real one-node Slurm cluster started on localhost (test/slurm/; about a minute).
  add_test(NAME pldm_slurm_sweep
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test/slurm/run_sweep.sh ${CATKIN_DEVEL_PREFIX}/${CATKIN_PACKAGE_BIN_DESTINATION}
      ${CMAKE_BINARY_DIR}/slurm_sweep)
  set_tests_properties(pldm_slurm_sweep PROPERTIES TIMEOUT 600 SKIP_RETURN_CODE 77)

  pldm_add_gtest(test_baselines baselines LIBS pldm_learning DEPENDS pldm_train pldm_eval TORCH_PCH)

  catkin_add_gtest(test_runtime test/runtime/test_torch_runtime.cpp)
  target_link_libraries(test_runtime pldm_runtime gtest_main)
  if(benchmark_FOUND)
    # The benchmarks parse the shipped configs: one short run proves they still start (it times nothing).
    add_test(NAME pldm_bench_train_runs COMMAND pldm_bench_train --benchmark_filter=BM_Replan/1/1/1/)
  endif()
endif()

# ---------------------------------------------------------------------------------------------------------------
# Diverse PointMaze. Layouts, trials and the fast renderer are plain C++ and are in pldm_core; MuJoCo
# physics and its OSMesa renderer live in pldm_mujoco so that pldm_core (and everything built on it) stays free of
# MuJoCo and OpenGL. libOSMesa is dlopen'ed at run time (a clear error if missing), so it is not linked here.
find_package(mujoco REQUIRED)
add_library(pldm_mujoco ${PLDM_MUJOCO_SOURCES})
target_include_directories(pldm_mujoco PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:include>)
target_link_libraries(pldm_mujoco PUBLIC pldm_core PRIVATE mujoco::mujoco ${CMAKE_DL_LIBS})
add_executable(pldm_maze_trials src/tools/pldm_maze_trials.cpp)
target_link_libraries(pldm_maze_trials PRIVATE pldm_mujoco CLI11::CLI11)
set_target_properties(pldm_maze_trials PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CATKIN_DEVEL_PREFIX}/${CATKIN_PACKAGE_BIN_DESTINATION})
if(benchmark_FOUND)
  add_executable(pldm_bench_maze bench/bench_maze.cpp)
  target_link_libraries(pldm_bench_maze PRIVATE pldm_mujoco benchmark::benchmark)
  target_compile_definitions(pldm_bench_maze PRIVATE PLDM_SOURCE_DIR="${CMAKE_CURRENT_SOURCE_DIR}")
  set_target_properties(pldm_bench_maze PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CATKIN_DEVEL_PREFIX}/${CATKIN_PACKAGE_BIN_DESTINATION})
endif()
if(CATKIN_ENABLE_TESTING)
  pldm_add_gtest(test_maze maze LIBS pldm_mujoco mujoco::mujoco DEPENDS pldm_generate pldm_maze_trials)
  # The random streams' fingerprint; scripts/fuzz.sh compares it with the clang build's (test/fuzz/).
  add_executable(pldm_draw_hash test/fuzz/draw_hash.cpp)
  target_link_libraries(pldm_draw_hash PRIVATE pldm_mujoco)
  set_target_properties(pldm_draw_hash PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CATKIN_DEVEL_PREFIX}/${CATKIN_PACKAGE_BIN_DESTINATION})
  add_dependencies(tests pldm_draw_hash)
endif()
install(TARGETS pldm_mujoco pldm_maze_trials
  ARCHIVE DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  RUNTIME DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
# The maze's registry entry, training data, controller conventions, PLDM evaluation and simulator oracle (libtorch +
# MuJoCo).
add_library(pldm_maze_learning
  src/envs/point_maze/eval.cpp
  src/envs/point_maze/oracle.cpp
  src/envs/point_maze/data_source.cpp
  src/envs/point_maze/io.cpp
  src/envs/point_maze/entry.cpp
)
target_include_directories(pldm_maze_learning PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:include>)
target_link_libraries(pldm_maze_learning PUBLIC pldm_learning pldm_mujoco PRIVATE spdlog::spdlog)
# Every shipped environment and method, registered by pldm::registerBuiltins() (tools and nodes call it first).
add_library(pldm_builtins src/builtins.cpp)
target_include_directories(pldm_builtins PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:include>)
target_link_libraries(pldm_builtins PUBLIC pldm_maze_learning pldm_ant_learning)
foreach(tool pldm_generate pldm_train pldm_eval pldm_latent_map pldm_experiment)
  target_link_libraries(${tool} PRIVATE pldm_builtins)
endforeach()
if(CATKIN_ENABLE_TESTING)
  pldm_add_gtest(test_maze_learning maze_learning LIBS pldm_builtins DEPENDS pldm_train pldm_eval pldm_generate)
endif()
install(TARGETS pldm_maze_learning pldm_builtins
  ARCHIVE DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  RUNTIME DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
# --- end of Diverse PointMaze ---

# ---------------------------------------------------------------------------------------------------------------
# Ant U-Maze. Its physics is in pldm_mujoco (cmake/core_sources.cmake); SAC and the directional expert need libtorch.
add_library(pldm_ant_learning
  src/methods/sac/sac.cpp
  src/envs/ant_umaze/expert.cpp
  src/envs/ant_umaze/generator.cpp
  src/envs/ant_umaze/io.cpp
  src/envs/ant_umaze/data_source.cpp
  src/envs/ant_umaze/entry.cpp
)
target_include_directories(pldm_ant_learning PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:include>)
target_link_libraries(pldm_ant_learning PUBLIC pldm_learning pldm_mujoco PRIVATE mujoco::mujoco)
add_executable(pldm_ant_expert src/tools/pldm_ant_expert.cpp)
target_link_libraries(pldm_ant_expert PRIVATE pldm_ant_learning CLI11::CLI11)
set_target_properties(pldm_ant_expert PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CATKIN_DEVEL_PREFIX}/${CATKIN_PACKAGE_BIN_DESTINATION})
if(CATKIN_ENABLE_TESTING)
  pldm_add_gtest(test_ant ant LIBS pldm_builtins pldm_ant_learning mujoco::mujoco DEPENDS pldm_ant_expert pldm_generate pldm_train pldm_eval TORCH_PCH)
endif()
install(TARGETS pldm_ant_learning pldm_ant_expert
  ARCHIVE DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  RUNTIME DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
# --- end of Ant U-Maze ---

# ---------------------------------------------------------------------------------------------------------------
# ROS layer, part 2 of 2: nodes, rostests, install rules.
include(cmake/ros.cmake)

# ---------------------------------------------------------------------------------------------------------------
install(TARGETS pldm_core pldm_runtime pldm_learning
  ARCHIVE DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  RUNTIME DESTINATION ${CATKIN_GLOBAL_BIN_DESTINATION})
install(TARGETS pldm_generate pldm_dataset_stats pldm_runtime_info pldm_train pldm_eval pldm_latent_map pldm_experiment
  RUNTIME DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
install(DIRECTORY include/pldm/ DESTINATION ${CATKIN_PACKAGE_INCLUDE_DESTINATION})
install(DIRECTORY config launch DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION} PATTERN README.md EXCLUDE)
