# rostests of the ROS layer (each is a ctest test, so scripts/test.sh fails when one fails). Included from
# cmake/ros.cmake inside if(CATKIN_ENABLE_TESTING).

# The small model the controller tests use is trained by a ctest fixture on every run (about 30 s), never
# committed: test/ros/train_test_model.sh -> ${PLDM_ROS_TEST_MODEL}/checkpoint.pt (+ probe.pt).
set(PLDM_ROS_TEST_MODEL ${CMAKE_BINARY_DIR}/ros_test_model)
add_test(NAME pldm_ros_test_model
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test/ros/train_test_model.sh ${PLDM_ROS_BIN}/pldm_train ${PLDM_ROS_TEST_MODEL})
set_tests_properties(pldm_ros_test_model PROPERTIES FIXTURES_SETUP pldm_ros_model TIMEOUT 300)

# The maze rostest's model, likewise trained on every run (test/ros/maze_test_train.yaml, about 2 minutes).
set(PLDM_ROS_MAZE_TEST_MODEL ${CMAKE_BINARY_DIR}/ros_maze_test_model)
add_test(NAME pldm_ros_maze_test_model
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test/ros/train_test_model.sh ${PLDM_ROS_BIN}/pldm_train
    ${PLDM_ROS_MAZE_TEST_MODEL} maze_test_train.yaml)
set_tests_properties(pldm_ros_maze_test_model PROPERTIES FIXTURES_SETUP pldm_ros_maze_model TIMEOUT 400)

# The policy rostest's model: a small GCIQL (test/ros/ros_policy_train.yaml, about a minute).
set(PLDM_ROS_POLICY_TEST_MODEL ${CMAKE_BINARY_DIR}/ros_policy_test_model)
add_test(NAME pldm_ros_policy_test_model
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test/ros/train_test_model.sh ${PLDM_ROS_BIN}/pldm_train
    ${PLDM_ROS_POLICY_TEST_MODEL} ros_policy_train.yaml)
set_tests_properties(pldm_ros_policy_test_model PROPERTIES FIXTURES_SETUP pldm_ros_policy_model TIMEOUT 400)

# The Ant controller rostest's model: a tiny SAC expert, its dataset and a small PLDM (test/ros/train_ant_test_model.sh,
# about 20 s).
set(PLDM_ROS_ANT_TEST_MODEL ${CMAKE_BINARY_DIR}/ros_ant_test_model)
add_test(NAME pldm_ros_ant_test_model
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test/ros/train_ant_test_model.sh ${PLDM_ROS_BIN} ${PLDM_ROS_ANT_TEST_MODEL})
set_tests_properties(pldm_ros_ant_test_model PROPERTIES FIXTURES_SETUP pldm_ros_ant_model TIMEOUT 300)

function(pldm_rostest name)  # pldm_rostest(<name> [NEEDS_MODEL|NEEDS_MAZE_MODEL|NEEDS_POLICY|NEEDS_ANT_MODEL] [LIBS ...] [DEPENDS ...])
  cmake_parse_arguments(arg "NEEDS_MODEL;NEEDS_MAZE_MODEL;NEEDS_POLICY;NEEDS_ANT_MODEL" "" "LIBS;DEPENDS" ${ARGN})
  add_rostest_gtest(test_ros_${name} test/ros/${name}.test test/ros/test_${name}.cpp)
  target_link_libraries(test_ros_${name} pldm_ros_adapters ${arg_LIBS})
  add_dependencies(test_ros_${name} ${PROJECT_NAME}_generate_messages_cpp ${arg_DEPENDS})
  target_compile_definitions(test_ros_${name} PRIVATE PLDM_SOURCE_DIR="${CMAKE_CURRENT_SOURCE_DIR}"
    PLDM_BIN_DIR="${PLDM_ROS_BIN}")
  set(ctest_name _ctest_${PROJECT_NAME}_rostest_test_ros_${name}.test)
  set_tests_properties(${ctest_name} PROPERTIES TIMEOUT 300)
  if(arg_NEEDS_MODEL)
    set_tests_properties(${ctest_name} PROPERTIES FIXTURES_REQUIRED pldm_ros_model
      ENVIRONMENT "PLDM_TEST_MODEL=${PLDM_ROS_TEST_MODEL}/checkpoint.pt")
  endif()
  if(arg_NEEDS_POLICY)
    set_tests_properties(${ctest_name} PROPERTIES FIXTURES_REQUIRED pldm_ros_policy_model
      ENVIRONMENT "PLDM_TEST_POLICY=${PLDM_ROS_POLICY_TEST_MODEL}/checkpoint.pt")
  endif()
  if(arg_NEEDS_ANT_MODEL)
    set_tests_properties(${ctest_name} PROPERTIES FIXTURES_REQUIRED pldm_ros_ant_model
      ENVIRONMENT "PLDM_ANT_TEST_MODEL=${PLDM_ROS_ANT_TEST_MODEL}/model/checkpoint.pt")
  endif()
  if(arg_NEEDS_MAZE_MODEL)
    set_tests_properties(${ctest_name} PROPERTIES FIXTURES_REQUIRED pldm_ros_maze_model
      ENVIRONMENT "PLDM_MAZE_TEST_MODEL=${PLDM_ROS_MAZE_TEST_MODEL}/checkpoint.pt")
  endif()
endfunction()

pldm_rostest(sim DEPENDS two_rooms_sim)
pldm_rostest(ant_sim DEPENDS ant_umaze_sim)
pldm_rostest(ant_controller NEEDS_ANT_MODEL DEPENDS ant_umaze_sim pldm_controller pldm_ant_expert pldm_generate pldm_train)
pldm_rostest(controller NEEDS_MODEL DEPENDS two_rooms_sim pldm_controller)
pldm_rostest(chaser DEPENDS two_rooms_sim chaser)
pldm_rostest(bag DEPENDS two_rooms_sim pldm_bag_to_dataset)
pldm_rostest(trainer LIBS pldm_learning DEPENDS world_model_trainer)
pldm_rostest(bag_train LIBS pldm_builtins DEPENDS two_rooms_sim pldm_random_teleop)
pldm_rostest(maze_controller NEEDS_MAZE_MODEL DEPENDS point_maze_sim pldm_controller)
pldm_rostest(policy_controller NEEDS_POLICY DEPENDS two_rooms_sim pldm_controller)

# The toy plane of docs/architecture.md as a simulator node over the generic SimNodeBase (test only, not installed).
add_executable(plane_sim test/ros/plane_sim_node.cpp src/ros/sim_node_base.cpp)
target_link_libraries(plane_sim PRIVATE pldm_ros_adapters)
add_dependencies(plane_sim ${PROJECT_NAME}_generate_messages_cpp ${PROJECT_NAME}_gencfg)
set_target_properties(plane_sim PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PLDM_ROS_BIN})
pldm_rostest(plane_sim DEPENDS plane_sim)

# The controller soak's load generator (scripts/soak.sh controller, test/ros/controller_soak.launch; not a ctest test).
add_executable(pldm_controller_soak test/ros/controller_soak.cpp)
target_link_libraries(pldm_controller_soak PRIVATE pldm_ros_adapters)
add_dependencies(pldm_controller_soak ${PROJECT_NAME}_generate_messages_cpp)
set_target_properties(pldm_controller_soak PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PLDM_ROS_BIN})

# Every launch file parses and names existing packages, nodes and files (roslaunch-check).
find_package(roslaunch REQUIRED)
roslaunch_add_file_check(launch)

# The main command (two_rooms_experiment.launch) end to end on a small scale: train, episodes, report, bag.
add_test(NAME pldm_ros_experiment_launch
  COMMAND ${CATKIN_ENV} bash ${CMAKE_CURRENT_SOURCE_DIR}/test/ros/run_experiment.sh ${CMAKE_BINARY_DIR}/ros_test_experiment)
set_tests_properties(pldm_ros_experiment_launch PROPERTIES TIMEOUT 300)

# The maze experiment launch end to end on a small scale: a 50-step training through the action, 2 trials on a
# held-out layout, the report, its PNG and the bag.
add_test(NAME pldm_ros_maze_experiment_launch
  COMMAND ${CATKIN_ENV} bash ${CMAKE_CURRENT_SOURCE_DIR}/test/ros/run_maze_experiment.sh
    ${CMAKE_BINARY_DIR}/ros_test_maze_experiment)
set_tests_properties(pldm_ros_maze_experiment_launch PROPERTIES TIMEOUT 300)

# The Ant launch end to end: a 30-step training through the action on the Ant fixture's dataset, 2 short trials, the
# report, its PNG and the bag.
add_test(NAME pldm_ros_ant_experiment_launch
  COMMAND ${CATKIN_ENV} bash ${CMAKE_CURRENT_SOURCE_DIR}/test/ros/run_ant_experiment.sh
    ${CMAKE_BINARY_DIR}/ros_test_ant_experiment ${PLDM_ROS_ANT_TEST_MODEL})
set_tests_properties(pldm_ros_ant_experiment_launch PROPERTIES TIMEOUT 300 FIXTURES_REQUIRED pldm_ros_ant_model)

# The chase launch end to end on the rostests' small model: a slow chaser, 5 episodes kept away by the controller
# (most must escape), 2 with no controller (each must be caught), the report, its PNG and the bag.
add_test(NAME pldm_ros_chase_experiment_launch
  COMMAND ${CATKIN_ENV} bash ${CMAKE_CURRENT_SOURCE_DIR}/test/ros/run_chase_experiment.sh
    ${CMAKE_BINARY_DIR}/ros_test_chase_experiment)
set_tests_properties(pldm_ros_chase_experiment_launch PROPERTIES TIMEOUT 400 FIXTURES_REQUIRED pldm_ros_model
  ENVIRONMENT "PLDM_TEST_MODEL=${PLDM_ROS_TEST_MODEL}/checkpoint.pt")
