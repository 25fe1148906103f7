# ROS layer, part 1 of 2: catkin components, msg/srv/action and dynamic_reconfigure generation.
# Included from CMakeLists.txt before catkin_package() (generate_messages and gencfg must precede it).
set(PLDM_ROS_COMPONENTS
  roscpp std_msgs std_srvs geometry_msgs nav_msgs sensor_msgs visualization_msgs actionlib_msgs actionlib
  tf2 tf2_ros tf2_geometry_msgs cv_bridge image_transport rosbag dynamic_reconfigure message_generation)
find_package(catkin REQUIRED COMPONENTS ${PLDM_ROS_COMPONENTS})
find_package(OpenCV REQUIRED COMPONENTS core)

add_message_files(DIRECTORY msg FILES ControllerStatus.msg)
add_service_files(DIRECTORY srv FILES SetGoal.srv SetAvoidTarget.srv LoadCheckpoint.srv RenderObservation.srv
  Teleport.srv LoadLayout.srv SetSpeed.srv)
add_action_files(DIRECTORY action FILES TrainWorldModel.action)
generate_messages(DEPENDENCIES std_msgs geometry_msgs sensor_msgs actionlib_msgs)
generate_dynamic_reconfigure_options(cfg/Controller.cfg)

set(PLDM_ROS_CATKIN_DEPENDS
  message_runtime roscpp std_msgs std_srvs geometry_msgs nav_msgs sensor_msgs visualization_msgs actionlib_msgs
  actionlib tf2 tf2_ros cv_bridge image_transport rosbag dynamic_reconfigure)
