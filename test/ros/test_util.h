#pragma once
// Helpers shared by the pldm rostest nodes.

#include <geometry_msgs/PoseStamped.h>
#include <gtest/gtest.h>
#include <ros/ros.h>

#include <chrono>
#include <functional>
#include <thread>

namespace pldm_ros_test
{
/// The main() of every rostest node: gtest and ROS initialised, callbacks on `spinner_threads` threads while the
/// tests run.
inline int runRosTests(int argc, char** argv, const char* node_name, int spinner_threads = 1)
{
  testing::InitGoogleTest(&argc, argv);
  ros::init(argc, argv, node_name);
  ros::AsyncSpinner spinner(spinner_threads);
  spinner.start();
  const int rc = RUN_ALL_TESTS();
  spinner.stop();
  ros::shutdown();
  return rc;
}

/// A map-frame pose at (x, y) metres.
inline geometry_msgs::PoseStamped pose(double x, double y, const std::string& frame = "map")
{
  geometry_msgs::PoseStamped p;
  p.header.frame_id = frame;
  p.header.stamp = ros::Time::now();
  p.pose.position.x = x;
  p.pose.position.y = y;
  p.pose.orientation.w = 1.0;
  return p;
}

/// Polls `cond` every 10 ms until it holds or `timeout_s` passes; returns whether it held.
inline bool waitFor(const std::function<bool()>& cond, double timeout_s)
{
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
  while (std::chrono::steady_clock::now() < end)
  {
    if (cond())
      return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return cond();
}

}  // namespace pldm_ros_test
