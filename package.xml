<?xml version="1.0"?>
<package format="3">
  <name>pldm</name>
  <version>0.1.0</version>
  <description>
    PLDM: Planning with a Latent Dynamics Model. Learns a JEPA world model from reward-free offline robot
    trajectories and plans with latent MPPI. Simulated robots (Two-Rooms, Diverse PointMaze, Ant U-Maze), offline
    dataset generation, a world-model trainer, a PLDM MPC controller and the paper's baselines.
  </description>
  <maintainer email="pldm@example.com">pldm developers</maintainer>
  <license>MIT</license>

  <buildtool_depend>catkin</buildtool_depend>

  <depend>eigen</depend>
  <depend>yaml-cpp</depend>
  <depend>libzip</depend>
  <depend>fmt</depend>
  <depend>spdlog</depend>
  <depend>nlohmann-json</depend>
  <depend>libopencv-dev</depend>
  <build_depend>libcli11-dev</build_depend>
  <depend>libtorch-dev</depend>
  <depend>libgloo-dev</depend>
  <depend>libmujoco-dev</depend>
  <exec_depend>libosmesa6-dev</exec_depend>
  <exec_depend>libopenblas0-openmp</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>

  <!-- ROS layer (src/ros/, msg/, srv/, action/, cfg/, launch/) -->
  <build_depend>message_generation</build_depend>
  <exec_depend>message_runtime</exec_depend>
  <depend>roscpp</depend>
  <depend>std_msgs</depend>
  <depend>std_srvs</depend>
  <depend>geometry_msgs</depend>
  <depend>nav_msgs</depend>
  <depend>sensor_msgs</depend>
  <depend>visualization_msgs</depend>
  <depend>actionlib_msgs</depend>
  <depend>actionlib</depend>
  <depend>tf2</depend>
  <depend>tf2_ros</depend>
  <depend>tf2_geometry_msgs</depend>
  <depend>cv_bridge</depend>
  <depend>image_transport</depend>
  <depend>rosbag</depend>
  <depend>dynamic_reconfigure</depend>
  <exec_depend>roslaunch</exec_depend>

  <test_depend>gtest</test_depend>
  <test_depend>rostest</test_depend>
  <test_depend>benchmark</test_depend>

  <export>
  </export>
</package>
