// rostest of plane_sim, the toy plane over the generic SimNodeBase: rate, tf, teleport and its refusal, motion
// under cmd_vel, the speed bound and the edges, the watchdog, render_observation.

#include "sim_test_fixture.h"
#include "test_util.h"

#include <geometry_msgs/Twist.h>
#include <geometry_msgs/TwistStamped.h>
#include <gtest/gtest.h>
#include <nav_msgs/Odometry.h>
#include <pldm/RenderObservation.h>
#include <pldm/Teleport.h>
#include <ros/ros.h>
#include <tf2/exceptions.h>
#include <tf2_ros/buffer.h>
#include <tf2_ros/transform_listener.h>

#include <cmath>
#include <mutex>
#include <vector>

using pldm_ros_test::pose;
using pldm_ros_test::waitFor;

namespace
{
constexpr double kRate = 10.0, kMaxStep = 1.0;  // Hz; m per step (10 m/s)

class PlaneSimTest : public pldm_ros_test::SimNodeTest
{
protected:
  PlaneSimTest() : SimNodeTest("/plane_sim") {}
};

TEST_F(PlaneSimTest, PublishesOdometryAtTheRateAndTfFollowsTeleports)
{
  const size_t first = count();
  ASSERT_TRUE(waitFor([&] { return count() >= first + 21; }, 5.0)) << "odometry is far slower than 10 Hz";
  double span;
  {
    std::lock_guard<std::mutex> lock(m_);
    span = (odom_[first + 20].header.stamp - odom_[first].header.stamp).toSec();
  }
  EXPECT_NEAR(span, 20 / kRate, 0.5) << "20 odometry steps should span 2 s";
  EXPECT_EQ(last().header.frame_id, "odom");
  EXPECT_EQ(last().child_frame_id, "base_link");

  teleport(2.0, 3.0);
  tf2_ros::Buffer buffer;
  tf2_ros::TransformListener listener(buffer);
  const auto tf_at = [&](double x, double y) {
    try
    {
      const auto t = buffer.lookupTransform("map", "base_link", ros::Time(0)).transform.translation;
      return std::abs(t.x - x) < 1e-6 && std::abs(t.y - y) < 1e-6;
    }
    catch (const tf2::TransformException&)
    {
      return false;
    }
  };
  EXPECT_TRUE(waitFor([&] { return tf_at(2.0, 3.0); }, 5.0)) << "tf map->base_link is not at (2, 3)";
  teleport(7.0, 4.0);
  EXPECT_TRUE(waitFor([&] { return tf_at(7.0, 4.0); }, 2.0)) << "tf map->base_link does not follow the teleport";
}

TEST_F(PlaneSimTest, RefusesATeleportOffThePlane)
{
  teleport(2.0, 3.0);
  pldm::Teleport tp;
  tp.request.pose = pose(11.0, 5.0);
  ASSERT_TRUE(ros::service::call("/plane_sim/teleport", tp));
  EXPECT_FALSE(tp.response.success);
  EXPECT_NE(tp.response.message.find("outside"), std::string::npos) << tp.response.message;
  const size_t n = count();
  ASSERT_TRUE(waitFor([&] { return count() >= n + 2; }, 5.0)) << "the simulator stopped publishing";
  EXPECT_TRUE(at(2.0, 3.0)) << "a refused teleport moved the point";
}

TEST_F(PlaneSimTest, MovesUnderCommandAndWatchdogStopsIt)
{
  teleport(2.0, 3.0);
  drive(1.0, 0.0, 1.0);  // 1 m/s east for 1 s: 0.1 m per step
  const auto moved = last().pose.pose.position;
  EXPECT_NEAR(moved.x, 3.0, 0.35) << "the point did not move about 1 m under cmd_vel";
  EXPECT_NEAR(moved.y, 3.0, 1e-9);
  // Commands stop: after the 0.5 s timeout (plus a step) the point stands still.
  ASSERT_TRUE(waitFor([&] { return last().twist.twist.linear.x == 0.0; }, 3.0)) << "the watchdog did not stop it";
  const auto held = last();
  const size_t n = count();
  ASSERT_TRUE(waitFor([&] { return count() >= n + 3; }, 5.0)) << "the simulator stopped publishing";
  EXPECT_DOUBLE_EQ(last().pose.pose.position.x, held.pose.pose.position.x);
  EXPECT_DOUBLE_EQ(last().pose.pose.position.y, held.pose.pose.position.y);
}

TEST_F(PlaneSimTest, LimitsTheSpeedAndStaysOnThePlane)
{
  teleport(5.0, 2.0);
  const size_t first = count();
  drive(0.0, 100.0, 1.0);  // 100 m/s north: 10 times the bound, and past the top edge
  // 8 m to go at 1 m per step; the last command keeps it going for the 0.5 s timeout.
  ASSERT_TRUE(waitFor([&] { return last().pose.pose.position.y == 10.0; }, 1.5)) << "it never reached the top edge";
  std::lock_guard<std::mutex> lock(m_);
  ASSERT_GT(odom_.size(), first + 5);
  for (size_t i = first + 1; i < odom_.size(); ++i)
  {
    const auto& p = odom_[i].pose.pose.position;
    EXPECT_LE(std::abs(p.y - odom_[i - 1].pose.pose.position.y), kMaxStep + 1e-6) << "step " << i;
    EXPECT_LE(p.y, 10.0) << "step " << i;
  }
  for (const auto& a : applied_)
    EXPECT_LE(std::hypot(a.twist.linear.x, a.twist.linear.y), kMaxStep * kRate + 1e-6);
}

TEST_F(PlaneSimTest, RendersAnObservationAtAPose)
{
  pldm::RenderObservation r;
  r.request.pose = pose(7.0, 7.0);
  ASSERT_TRUE(ros::service::call("/plane_sim/render_observation", r));
  ASSERT_TRUE(r.response.success) << r.response.message;
  const auto& img = r.response.observation;
  EXPECT_EQ(img.encoding, "rgb8");
  ASSERT_EQ(img.width, 10u);
  ASSERT_EQ(img.height, 10u);
  ASSERT_EQ(img.data.size(), 10u * 10u * 3u);
  // (7, 7) m is column 7, row 2 (row 0 is y = 10 m): the only lit pixel.
  for (size_t i = 0; i < 100u; ++i)
    EXPECT_EQ(img.data[3 * i], i == 2u * 10u + 7u ? 255 : 0) << "pixel " << i;
  r.request.pose = pose(-1.0, 5.0);
  ASSERT_TRUE(ros::service::call("/plane_sim/render_observation", r));
  EXPECT_FALSE(r.response.success);
}

}  // namespace

int main(int argc, char** argv)
{
  return pldm_ros_test::runRosTests(argc, argv, "test_plane_sim", 1);
}
