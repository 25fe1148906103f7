// rostest of two_rooms_sim: what it publishes, the watchdog, non-finite and over-large commands, services.

#include "sim_test_fixture.h"
#include "test_util.h"

#include <geometry_msgs/Twist.h>
#include <geometry_msgs/TwistStamped.h>
#include <gtest/gtest.h>
#include <nav_msgs/Odometry.h>
#include <pldm/RenderObservation.h>
#include <pldm/Teleport.h>
#include <ros/ros.h>
#include <sensor_msgs/Image.h>
#include <std_srvs/Trigger.h>
#include <tf2_ros/buffer.h>
#include <tf2_ros/transform_listener.h>
#include <visualization_msgs/Marker.h>

#include <ros/topic.h>

#include <cmath>
#include <limits>
#include <mutex>
#include <vector>

using pldm_ros_test::pose;
using pldm_ros_test::waitFor;

namespace
{
constexpr double kMpp = 0.1, kRate = 10.0, kMaxStepPx = 2.5;

class SimTest : public pldm_ros_test::SimNodeTest
{
protected:
  SimTest() : SimNodeTest("/two_rooms_sim") {}
};

TEST_F(SimTest, PublishesObservationOdometryAndTf)
{
  const auto img = ros::topic::waitForMessage<sensor_msgs::Image>("observation", nh_, ros::Duration(5));
  ASSERT_TRUE(img);
  EXPECT_EQ(img->encoding, "8UC2");
  EXPECT_EQ(img->width, 65u);
  EXPECT_EQ(img->height, 65u);
  EXPECT_EQ(img->data.size(), 65u * 65u * 2u);
  const auto o = last();
  EXPECT_EQ(o.header.frame_id, "odom");
  EXPECT_EQ(o.child_frame_id, "base_link");
  tf2_ros::Buffer buffer;
  tf2_ros::TransformListener listener(buffer);
  const auto t = buffer.lookupTransform("map", "base_link", ros::Time(0), ros::Duration(5));
  EXPECT_NEAR(t.transform.translation.x, last().pose.pose.position.x, 0.5);
}

TEST_F(SimTest, PublishesTheWallsAsALatchedMarker)
{
  // Subscribed after the sim published it: only a latched topic delivers it.
  const auto mk = ros::topic::waitForMessage<visualization_msgs::Marker>("walls", nh_, ros::Duration(5));
  ASSERT_TRUE(mk);
  EXPECT_EQ(mk->header.frame_id, "map");
  EXPECT_EQ(mk->type, visualization_msgs::Marker::CUBE_LIST);
  EXPECT_NEAR(mk->scale.x, kMpp, 1e-9);
  EXPECT_GT(mk->points.size(), 4u * 60u);  // four borders and the middle wall
  const auto has = [&](double x, double y) {
    for (const auto& p : mk->points)
      if (std::abs(p.x - x) < 1e-6 && std::abs(p.y - y) < 1e-6)
        return true;
    return false;
  };
  EXPECT_TRUE(has(3.2, 3.2));   // the middle wall below the door
  EXPECT_FALSE(has(3.2, 5.4));  // the door
  EXPECT_TRUE(has(0.4, 3.2));   // the left border
  EXPECT_TRUE(has(3.2, 0.4));   // the bottom border
  EXPECT_FALSE(has(1.6, 3.2));  // the left room's centre
  EXPECT_FALSE(has(4.8, 3.2));  // the right room's centre
}

TEST_F(SimTest, MovesUnderCommandAndWatchdogStopsIt)
{
  teleport(1.6, 3.2);  // pixel (16, 32), the left room's centre
  drive(0.5, 0.0, 1.0);  // 0.5 m/s = 0.5 px per 10 Hz step, east
  const double x_moved = last().pose.pose.position.x;
  EXPECT_GT(x_moved, 1.6 + 0.2) << "the robot did not move under cmd_vel";
  EXPECT_LT(x_moved, 1.6 + 0.8);
  // Commands stop: after the 0.5 s timeout the robot must stand still.
  ros::WallDuration(1.0).sleep();
  const auto held = last();
  ros::WallDuration(1.0).sleep();
  const auto later = last();
  EXPECT_GT(later.header.stamp, held.header.stamp) << "the simulator stopped publishing";
  EXPECT_DOUBLE_EQ(later.pose.pose.position.x, held.pose.pose.position.x) << "the watchdog did not stop the robot";
  EXPECT_DOUBLE_EQ(later.pose.pose.position.y, held.pose.pose.position.y);
  EXPECT_EQ(later.twist.twist.linear.x, 0.0);
}

TEST_F(SimTest, IgnoresNonFiniteCommandsAndClampsLargeOnes)
{
  teleport(1.6, 3.2);
  drive(std::nan(""), 0.0, 0.6);
  drive(std::numeric_limits<double>::infinity(), 1.0, 0.6);
  auto o = last();
  EXPECT_TRUE(std::isfinite(o.pose.pose.position.x) && std::isfinite(o.pose.pose.position.y));
  EXPECT_NEAR(o.pose.pose.position.x, 1.6, 1e-9) << "a non-finite command moved the robot";
  // 100 m/s north is far over the bound: each step may move at most max_step_px.
  const size_t first = count();
  drive(0.0, 100.0, 0.8);
  std::lock_guard<std::mutex> lock(m_);
  ASSERT_GT(odom_.size(), first + 3);
  int moving = 0;
  for (size_t i = first + 1; i < odom_.size(); ++i)
  {
    const double dy = odom_[i].pose.pose.position.y - odom_[i - 1].pose.pose.position.y;
    EXPECT_LE(std::abs(dy), kMaxStepPx * kMpp + 1e-6) << "step " << i;
    moving += dy > 0.5 * kMaxStepPx * kMpp ? 1 : 0;
  }
  EXPECT_GT(moving, 0);
  for (const auto& a : applied_)
    EXPECT_LE(std::hypot(a.twist.linear.x, a.twist.linear.y), kMaxStepPx * kMpp * kRate + 1e-6);
}

TEST_F(SimTest, ServicesValidatePoses)
{
  pldm::Teleport tp;
  tp.request.pose = pose(10.0, 3.0);
  ASSERT_TRUE(ros::service::call("/two_rooms_sim/teleport", tp));
  EXPECT_FALSE(tp.response.success);
  EXPECT_NE(tp.response.message.find("outside the map"), std::string::npos) << tp.response.message;
  tp.request.pose = pose(std::nan(""), 3.0);
  ASSERT_TRUE(ros::service::call("/two_rooms_sim/teleport", tp));
  EXPECT_FALSE(tp.response.success);
  EXPECT_NE(tp.response.message.find("not finite"), std::string::npos) << tp.response.message;
  tp.request.pose = pose(3.2, 2.4);  // pixel (32, 40): inside the middle wall, below the door
  ASSERT_TRUE(ros::service::call("/two_rooms_sim/teleport", tp));
  EXPECT_FALSE(tp.response.success);
  EXPECT_NE(tp.response.message.find("wall"), std::string::npos) << tp.response.message;
  tp.request.pose = pose(1.6, 3.2, "odom");
  ASSERT_TRUE(ros::service::call("/two_rooms_sim/teleport", tp));
  EXPECT_FALSE(tp.response.success) << "a pose in another frame was accepted";

  pldm::RenderObservation r;
  r.request.pose = pose(1.6, 3.2);  // pixel (16, 32)
  ASSERT_TRUE(ros::service::call("/two_rooms_sim/render_observation", r));
  ASSERT_TRUE(r.response.success) << r.response.message;
  ASSERT_EQ(r.response.observation.encoding, "8UC2");
  ASSERT_EQ(r.response.observation.data.size(), 65u * 65u * 2u);
  const auto& d = r.response.observation.data;
  size_t best = 0;
  for (size_t i = 0; i < 65u * 65u; ++i)
    if (d[2 * i] > d[2 * best])
      best = i;
  EXPECT_EQ(best % 65, 16u);
  EXPECT_EQ(best / 65, 32u);
  r.request.pose = pose(-1.0, 3.2);
  ASSERT_TRUE(ros::service::call("/two_rooms_sim/render_observation", r));
  EXPECT_FALSE(r.response.success);

  teleport(2.0, 2.0);
  std_srvs::Trigger reset;
  ASSERT_TRUE(ros::service::call("/two_rooms_sim/reset", reset));
  EXPECT_TRUE(reset.response.success);
  EXPECT_TRUE(waitFor([&] { return std::abs(last().pose.pose.position.x - 1.6) < 1e-9; }, 2.0));
}

}  // namespace

int main(int argc, char** argv)
{
  return pldm_ros_test::runRosTests(argc, argv, "test_sim", 1);
}
