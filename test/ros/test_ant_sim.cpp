// rostest of ant_umaze_sim: what it publishes, effort commands and their checks, the watchdog, reset and teleport.

#include "test_util.h"

#include <gtest/gtest.h>
#include <nav_msgs/Odometry.h>
#include <pldm/Teleport.h>
#include <ros/ros.h>
#include <ros/topic.h>
#include <sensor_msgs/JointState.h>
#include <std_msgs/Float64MultiArray.h>
#include <std_srvs/Trigger.h>
#include <tf2_ros/buffer.h>
#include <tf2_ros/transform_listener.h>
#include <visualization_msgs/MarkerArray.h>

#include <cmath>
#include <limits>
#include <mutex>
#include <vector>

using pldm_ros_test::pose;
using pldm_ros_test::waitFor;

namespace
{
class AntSimTest : public ::testing::Test
{
protected:
  void SetUp() override
  {
    odom_sub_ = nh_.subscribe("odom", 100, &AntSimTest::onOdom, this);
    applied_sub_ = nh_.subscribe("applied_effort", 100, &AntSimTest::onApplied, this);
    cmd_pub_ = nh_.advertise<std_msgs::Float64MultiArray>("effort_cmd", 10);
    ASSERT_TRUE(ros::service::waitForService("/ant_umaze_sim/teleport", ros::Duration(20)));
    ASSERT_TRUE(waitFor([&] { return cmd_pub_.getNumSubscribers() > 0 && odomCount() > 0; }, 10.0));
  }
  void TearDown() override
  {
    odom_sub_.shutdown();
    applied_sub_.shutdown();
  }
  void onOdom(const nav_msgs::Odometry& o)
  {
    std::lock_guard<std::mutex> lock(m_);
    odom_.push_back(o);
  }
  void onApplied(const std_msgs::Float64MultiArray& a)
  {
    std::lock_guard<std::mutex> lock(m_);
    applied_.push_back(a.data);
  }
  size_t odomCount()
  {
    std::lock_guard<std::mutex> lock(m_);
    return odom_.size();
  }
  nav_msgs::Odometry lastOdom()
  {
    std::lock_guard<std::mutex> lock(m_);
    return odom_.back();
  }
  std::vector<double> lastApplied()
  {
    std::lock_guard<std::mutex> lock(m_);
    return applied_.empty() ? std::vector<double>() : applied_.back();
  }
  /// Publishes `efforts` at 20 Hz for `seconds`.
  void command(const std::vector<double>& efforts, double seconds)
  {
    std_msgs::Float64MultiArray m;
    m.data = efforts;
    const ros::Time end = ros::Time::now() + ros::Duration(seconds);
    while (ros::Time::now() < end)
    {
      cmd_pub_.publish(m);
      ros::Duration(0.05).sleep();
    }
  }
  bool teleport(double x, double y, std::string* message = nullptr)
  {
    pldm::Teleport srv;
    srv.request.pose = pose(x, y);
    EXPECT_TRUE(ros::service::call("/ant_umaze_sim/teleport", srv));
    if (message)
      *message = srv.response.message;
    return srv.response.success;
  }

  ros::NodeHandle nh_;
  ros::Subscriber odom_sub_, applied_sub_;
  ros::Publisher cmd_pub_;
  std::mutex m_;
  std::vector<nav_msgs::Odometry> odom_;
  std::vector<std::vector<double>> applied_;
};

TEST_F(AntSimTest, PublishesJointStatesOdometryTfAndTheMaze)
{
  const auto js = ros::topic::waitForMessage<sensor_msgs::JointState>("joint_states", nh_, ros::Duration(5));
  ASSERT_TRUE(js);
  const std::vector<std::string> names = {"hip_1", "ankle_1", "hip_2", "ankle_2", "hip_3", "ankle_3", "hip_4", "ankle_4"};
  EXPECT_EQ(js->name, names);
  EXPECT_EQ(js->position.size(), 8u);
  EXPECT_EQ(js->velocity.size(), 8u);
  EXPECT_EQ(js->effort.size(), 8u);
  const auto o = lastOdom();
  EXPECT_EQ(o.header.frame_id, "odom");
  EXPECT_EQ(o.child_frame_id, "base_link");
  EXPECT_GT(o.pose.pose.position.z, 0.2);  // the torso stands
  const auto& q = o.pose.pose.orientation;
  EXPECT_NEAR(q.w * q.w + q.x * q.x + q.y * q.y + q.z * q.z, 1.0, 1e-9);
  tf2_ros::Buffer buffer;
  tf2_ros::TransformListener listener(buffer);
  const auto t = buffer.lookupTransform("map", "base_link", ros::Time(0), ros::Duration(5));
  EXPECT_NEAR(t.transform.translation.x, lastOdom().pose.pose.position.x, 0.5);
  EXPECT_GT(t.transform.translation.z, 0.2);  // the full 6-DoF pose, not a planar one
  // Subscribed after it was published: only a latched topic delivers it. 18 wall cells of 4 m.
  const auto mk = ros::topic::waitForMessage<visualization_msgs::MarkerArray>("/ant_umaze_sim/maze", nh_,
                                                                              ros::Duration(5));
  ASSERT_TRUE(mk);
  EXPECT_EQ(mk->markers.size(), 18u);
  EXPECT_EQ(mk->markers.front().header.frame_id, "map");
  EXPECT_DOUBLE_EQ(mk->markers.front().scale.x, 4.0);
}

TEST_F(AntSimTest, AppliesEffortsChecksThemAndTheWatchdogRelaxes)
{
  ASSERT_TRUE(teleport(0.0, 0.0));
  command({0.5, -0.5, 0.5, -0.5, 0.5, -0.5, 0.5, 2.0}, 1.0);  // the last is clipped
  const auto a = lastApplied();
  ASSERT_EQ(a.size(), 8u);
  EXPECT_DOUBLE_EQ(a[0], 0.5);
  EXPECT_DOUBLE_EQ(a[7], 1.0);
  // A command of the wrong length or with a NaN is ignored: the previous one stays until the watchdog (1 s here).
  command({0.1, 0.2}, 0.2);
  EXPECT_DOUBLE_EQ(lastApplied()[0], 0.5);
  command({std::numeric_limits<double>::quiet_NaN(), 0, 0, 0, 0, 0, 0, 0}, 0.2);
  EXPECT_DOUBLE_EQ(lastApplied()[0], 0.5);
  // No fresh (valid) command for the timeout: zero effort.
  ASSERT_TRUE(waitFor([&] { return lastApplied().size() == 8 && lastApplied()[0] == 0.0; }, 3.0));
  for (double v : lastApplied())
    EXPECT_EQ(v, 0.0);
  const auto js = ros::topic::waitForMessage<sensor_msgs::JointState>("joint_states", nh_, ros::Duration(5));
  ASSERT_TRUE(js);
  for (double e : js->effort)
    EXPECT_EQ(e, 0.0);
}

TEST_F(AntSimTest, TeleportChecksTheMazeAndResetReturnsToTheStart)
{
  std::string why;
  EXPECT_FALSE(teleport(4.0, 4.0, &why));
  EXPECT_NE(why.find("not in a free cell"), std::string::npos) << why;
  EXPECT_FALSE(teleport(30.0, 0.0, &why));
  ASSERT_TRUE(teleport(8.0, 8.0, &why)) << why;
  ASSERT_TRUE(waitFor([&] { return std::abs(lastOdom().pose.pose.position.x - 8.0) < 0.3; }, 5.0));
  std_srvs::Trigger reset;
  ASSERT_TRUE(ros::service::call("/ant_umaze_sim/reset", reset));
  EXPECT_TRUE(reset.response.success);
  ASSERT_TRUE(waitFor([&] { return std::hypot(lastOdom().pose.pose.position.x, lastOdom().pose.pose.position.y) < 0.3; },
                      5.0));
}

}  // namespace

int main(int argc, char** argv)
{
  return pldm_ros_test::runRosTests(argc, argv, "test_ant_sim", 1);
}
