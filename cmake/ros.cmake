# ROS layer, part 2 of 2: the node adapters, the rostests and their install rules. Included at the end of
# CMakeLists.txt; every node is a thin wrapper over pldm_core / pldm_learning.
set(PLDM_ROS_BIN ${CATKIN_DEVEL_PREFIX}/${CATKIN_PACKAGE_BIN_DESTINATION})

# Message <-> core conversions, bag reading, the simulator nodes' state publishing and service answers, and the
# experiment runner's service calls and checkpoint training: shared by the nodes.
add_library(pldm_ros_adapters src/ros/conversions.cpp src/ros/bag_stream.cpp src/ros/sim_node_util.cpp
  src/ros/experiment_runner_util.cpp)
target_include_directories(pldm_ros_adapters SYSTEM PUBLIC ${catkin_INCLUDE_DIRS} ${OpenCV_INCLUDE_DIRS})
target_link_libraries(pldm_ros_adapters PUBLIC pldm_core ${catkin_LIBRARIES} ${OpenCV_LIBS})
add_dependencies(pldm_ros_adapters ${PROJECT_NAME}_generate_messages_cpp ${PROJECT_NAME}_gencfg)
# The nodes link it: an install space (colcon, catkin_make install) needs it beside pldm_core.
install(TARGETS pldm_ros_adapters
  ARCHIVE DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION})

function(pldm_ros_node name source)
  add_executable(${name} ${source})
  target_link_libraries(${name} PRIVATE pldm_ros_adapters ${ARGN})
  add_dependencies(${name} ${PROJECT_NAME}_generate_messages_cpp ${PROJECT_NAME}_gencfg)
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PLDM_ROS_BIN})
  install(TARGETS ${name} RUNTIME DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
endfunction()

pldm_ros_node(two_rooms_sim src/ros/two_rooms_sim_node.cpp)
pldm_ros_node(chaser src/ros/chaser_node.cpp)
target_sources(two_rooms_sim PRIVATE src/ros/sim_node_base.cpp)
pldm_ros_node(pldm_controller src/ros/pldm_controller_node.cpp pldm_builtins)
pldm_ros_node(world_model_trainer src/ros/world_model_trainer_node.cpp pldm_builtins)
pldm_ros_node(pldm_bag_to_dataset src/ros/pldm_bag_to_dataset.cpp CLI11::CLI11)
pldm_ros_node(pldm_experiment_runner src/ros/pldm_experiment_runner.cpp pldm_builtins)
pldm_ros_node(pldm_random_teleop src/ros/pldm_random_teleop_node.cpp)
pldm_ros_node(point_maze_sim src/ros/point_maze_sim_node.cpp pldm_mujoco)
target_sources(point_maze_sim PRIVATE src/ros/sim_node_base.cpp)
pldm_ros_node(ant_umaze_sim src/ros/ant_umaze_sim_node.cpp pldm_mujoco)

install(DIRECTORY msg srv action cfg rviz DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})
# rosbag record that creates the bag's folder first (used by two_rooms_experiment.launch).
install(PROGRAMS scripts/pldm_record.sh DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION} RENAME pldm_record)
configure_file(scripts/pldm_record.sh ${PLDM_ROS_BIN}/pldm_record COPYONLY)

if(CATKIN_ENABLE_TESTING)
  find_package(rostest REQUIRED)
  include(cmake/ros_tests.cmake)
endif()
