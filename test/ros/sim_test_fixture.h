#pragma once
// The fixture of the simulator-node rostests (two_rooms_sim, the toy plane_sim): odometry and applied commands
// recorded from the spinner thread, cmd_vel, and the ~teleport service of the simulator under test.

#include "test_util.h"

#include <geometry_msgs/Twist.h>
#include <geometry_msgs/TwistStamped.h>
#include <gtest/gtest.h>
#include <nav_msgs/Odometry.h>
#include <pldm/Teleport.h>
#include <ros/ros.h>

#include <cmath>
#include <mutex>
#include <string>
#include <vector>

namespace pldm_ros_test
{
class SimNodeTest : public ::testing::Test
{
protected:
  /// `sim` is the simulator node's name ("/two_rooms_sim").
  explicit SimNodeTest(std::string sim) : sim_(std::move(sim)) {}

  void SetUp() override
  {
    odom_sub_ = nh_.subscribe("odom", 100, &SimNodeTest::onOdom, this);
    applied_sub_ = nh_.subscribe("applied_cmd", 100, &SimNodeTest::onApplied, this);
    cmd_pub_ = nh_.advertise<geometry_msgs::Twist>("cmd_vel", 10);
    ASSERT_TRUE(ros::service::waitForService(sim_ + "/teleport", ros::Duration(20)));
    ASSERT_TRUE(waitFor([&] { return cmd_pub_.getNumSubscribers() > 0 && count() > 0; }, 10.0));
  }

  void TearDown() override
  {
    // Unsubscribe before the members the callbacks write to are destroyed (the spinner thread keeps running).
    odom_sub_.shutdown();
    applied_sub_.shutdown();
  }

  void onOdom(const nav_msgs::Odometry& o)
  {
    std::lock_guard<std::mutex> lock(m_);
    odom_.push_back(o);
  }
  void onApplied(const geometry_msgs::TwistStamped& t)
  {
    std::lock_guard<std::mutex> lock(m_);
    applied_.push_back(t);
  }
  size_t count()
  {
    std::lock_guard<std::mutex> lock(m_);
    return odom_.size();
  }
  nav_msgs::Odometry last()
  {
    std::lock_guard<std::mutex> lock(m_);
    return odom_.back();
  }
  /// Whether the last odometry puts the robot at (x, y) m.
  bool at(double x, double y)
  {
    const auto p = last().pose.pose.position;
    return std::abs(p.x - x) < 1e-6 && std::abs(p.y - y) < 1e-6;
  }
  /// Teleports the robot to (x, y) m and waits until odometry reports it there.
  void teleport(double x, double y)
  {
    pldm::Teleport srv;
    srv.request.pose = pose(x, y);
    ASSERT_TRUE(ros::service::call(sim_ + "/teleport", srv));
    ASSERT_TRUE(srv.response.success) << srv.response.message;
    ASSERT_TRUE(waitFor([&] { return at(x, y); }, 5.0)) << "odometry does not report the teleport";
  }
  /// Publishes (vx, vy) m/s at 20 Hz for `seconds`.
  void drive(double vx, double vy, double seconds)
  {
    geometry_msgs::Twist cmd;
    cmd.linear.x = vx;
    cmd.linear.y = vy;
    const ros::WallTime end = ros::WallTime::now() + ros::WallDuration(seconds);
    while (ros::WallTime::now() < end)
    {
      cmd_pub_.publish(cmd);
      ros::WallDuration(0.05).sleep();
    }
  }

  std::string sim_;
  ros::NodeHandle nh_;
  ros::Subscriber odom_sub_, applied_sub_;
  ros::Publisher cmd_pub_;
  std::mutex m_;
  std::vector<nav_msgs::Odometry> odom_;
  std::vector<geometry_msgs::TwistStamped> applied_;
};

}  // namespace pldm_ros_test
