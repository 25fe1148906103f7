#pragma once
// The Two-Rooms controller rostests' fixture: two_rooms_sim + pldm_controller, with subscriptions to odometry,
// commands, status, planned path and rollouts, and calls of teleport, set_goal and load_checkpoint.

#include "test_util.h"

#include "pldm/common/rng.h"
#include "pldm/envs/two_rooms/env.h"

#include <dynamic_reconfigure/Reconfigure.h>
#include <geometry_msgs/Twist.h>
#include <gtest/gtest.h>
#include <nav_msgs/Odometry.h>
#include <nav_msgs/Path.h>
#include <pldm/ControllerStatus.h>
#include <pldm/LoadCheckpoint.h>
#include <pldm/SetAvoidTarget.h>
#include <pldm/SetGoal.h>
#include <pldm/Teleport.h>
#include <ros/ros.h>
#include <sensor_msgs/Image.h>
#include <std_srvs/Trigger.h>
#include <visualization_msgs/MarkerArray.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <mutex>

namespace pldm_ros_test
{
constexpr double kMpp = 0.1;

inline Eigen::Vector2d toMap(const Eigen::Vector2d& px)
{
  return {px.x() * kMpp, (64.0 - px.y()) * kMpp};
}

class ControllerTest : public ::testing::Test
{
protected:
  void SetUp() override
  {
    ros::NodeHandle pnh("~");
    pnh.getParam("checkpoint", checkpoint_);
    odom_sub_ = nh_.subscribe("odom", 100, &ControllerTest::onOdom, this);
    cmd_sub_ = nh_.subscribe("cmd_vel", 100, &ControllerTest::onCmd, this);
    status_sub_ = nh_.subscribe("/pldm_controller/status", 100, &ControllerTest::onStatus, this);
    path_sub_ = nh_.subscribe("/pldm_controller/planned_path", 10, &ControllerTest::onPath, this);
    marker_sub_ = nh_.subscribe("/pldm_controller/rollouts", 10, &ControllerTest::onMarkers, this);
    for (const char* s : {"/pldm_controller/set_goal", "/pldm_controller/load_checkpoint",
                          "/pldm_controller/clear_goal", "/two_rooms_sim/teleport"})
      ASSERT_TRUE(ros::service::waitForService(s, ros::Duration(30))) << s;
    ASSERT_TRUE(waitFor([&] { return statusCount() > 0 && lastStatus().model_loaded; }, 20.0))
        << "the controller did not load " << checkpoint_;
  }
  void TearDown() override
  {
    std_srvs::Trigger t;
    ros::service::call("/pldm_controller/clear_goal", t);
    // Unsubscribe before the members the callbacks write to are destroyed (the spinner threads keep running).
    for (auto* s : {&odom_sub_, &cmd_sub_, &status_sub_, &path_sub_, &marker_sub_})
      s->shutdown();
  }

  void onOdom(const nav_msgs::Odometry& o)
  {
    std::lock_guard<std::mutex> lock(m_);
    odom_.push_back(o);
  }
  void onCmd(const geometry_msgs::Twist& t)
  {
    std::lock_guard<std::mutex> lock(m_);
    cmds_.push_back(t);
  }
  void onStatus(const pldm::ControllerStatus& s)
  {
    std::lock_guard<std::mutex> lock(m_);
    status_.push_back(s);
  }
  void onPath(const nav_msgs::Path& p)
  {
    std::lock_guard<std::mutex> lock(m_);
    path_poses_ = p.poses.size();
  }
  void onMarkers(const visualization_msgs::MarkerArray& a)
  {
    std::lock_guard<std::mutex> lock(m_);
    markers_ = a.markers.size();
  }
  size_t statusCount()
  {
    std::lock_guard<std::mutex> lock(m_);
    return status_.size();
  }
  pldm::ControllerStatus lastStatus()
  {
    std::lock_guard<std::mutex> lock(m_);
    return status_.back();
  }
  size_t cmdCount()
  {
    std::lock_guard<std::mutex> lock(m_);
    return cmds_.size();
  }
  size_t odomCount()
  {
    std::lock_guard<std::mutex> lock(m_);
    return odom_.size();
  }
  Eigen::Vector2d position(size_t i)
  {
    std::lock_guard<std::mutex> lock(m_);
    return {odom_[i].pose.pose.position.x, odom_[i].pose.pose.position.y};
  }

  void teleport(const Eigen::Vector2d& xy)
  {
    pldm::Teleport tp;
    tp.request.pose = pose(xy.x(), xy.y());
    ASSERT_TRUE(ros::service::call("/two_rooms_sim/teleport", tp));
    ASSERT_TRUE(tp.response.success) << tp.response.message;
    ASSERT_TRUE(waitFor([&] { return odomCount() > 0 && (position(odomCount() - 1) - xy).norm() < 1e-6; }, 3.0));
  }
  pldm::SetGoal::Response setGoal(const geometry_msgs::PoseStamped& goal,
                                  const sensor_msgs::Image& image = sensor_msgs::Image())
  {
    pldm::SetGoal srv;
    srv.request.goal = goal;
    srv.request.goal_image = image;
    EXPECT_TRUE(ros::service::call("/pldm_controller/set_goal", srv));
    return srv.response;
  }
  /// Teleports to `start`, sets `goal` (map metres) and counts the robot's odometry steps until it is within the
  /// success distance of the goal or `budget` steps have passed; returns whether it got there, and the steps in
  /// `steps`.
  bool driveToGoal(const Eigen::Vector2d& start, const Eigen::Vector2d& goal, int budget, int* steps_out = nullptr)
  {
    teleport(start);
    const auto r = setGoal(pose(goal.x(), goal.y()));
    EXPECT_TRUE(r.success) << r.message;
    if (!r.success)
      return false;
    const size_t first = odomCount();
    bool reached = false;
    int steps = 0;
    waitFor(
        [&] {
          while (odomCount() > first + static_cast<size_t>(steps) && steps < budget && !reached)
          {
            ++steps;
            reached = (position(first + steps - 1) - goal).norm() < std::sqrt(2.0) * kMpp;
          }
          return reached || steps >= budget;
        },
        budget / 10.0 + 20.0);
    if (steps_out)
      *steps_out = steps;
    return reached;
  }
  pldm::LoadCheckpoint::Response load(const std::string& path)
  {
    pldm::LoadCheckpoint srv;
    srv.request.path = path;
    EXPECT_TRUE(ros::service::call("/pldm_controller/load_checkpoint", srv));
    return srv.response;
  }

  ros::NodeHandle nh_;
  std::string checkpoint_;
  ros::Subscriber odom_sub_, cmd_sub_, status_sub_, path_sub_, marker_sub_;
  std::mutex m_;
  std::vector<nav_msgs::Odometry> odom_;
  std::vector<geometry_msgs::Twist> cmds_;
  std::vector<pldm::ControllerStatus> status_;
  size_t path_poses_ = 0, markers_ = 0;
};

}  // namespace pldm_ros_test
