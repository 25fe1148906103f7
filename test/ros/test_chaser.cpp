// rostest of the chaser node: it follows the shortest path through the door and catches a robot with no
// controller, one step per simulator step; bad speeds and poses are refused and it keeps running.

#include "controller_test_fixture.h"  // toMap, kMpp

#include <geometry_msgs/PoseStamped.h>
#include <gtest/gtest.h>
#include <nav_msgs/Odometry.h>
#include <pldm/SetSpeed.h>
#include <pldm/Teleport.h>
#include <ros/ros.h>
#include <visualization_msgs/Marker.h>

#include <Eigen/Core>

#include <cmath>
#include <limits>
#include <mutex>
#include <set>
#include <vector>

using pldm_ros_test::pose;
using pldm_ros_test::waitFor;

namespace
{
using pldm_ros_test::kMpp;
using pldm_ros_test::toMap;

class ChaserTest : public ::testing::Test
{
protected:
  void SetUp() override
  {
    pose_sub_ = nh_.subscribe("/chaser/pose", 100, &ChaserTest::onPose, this);
    marker_sub_ = nh_.subscribe("/chaser/marker", 10, &ChaserTest::onMarker, this);
    odom_sub_ = nh_.subscribe("odom", 10, &ChaserTest::onOdom, this);
    for (const char* s : {"/chaser/set_speed", "/chaser/reset", "/two_rooms_sim/teleport"})
      ASSERT_TRUE(ros::service::waitForService(s, ros::Duration(30))) << s;
    ASSERT_TRUE(waitFor([&] { return poseCount() > 0; }, 10.0)) << "no chaser pose";
  }
  void TearDown() override
  {
    for (auto* s : {&pose_sub_, &marker_sub_, &odom_sub_})
      s->shutdown();
  }
  void onPose(const geometry_msgs::PoseStamped& p)
  {
    std::lock_guard<std::mutex> lock(m_);
    poses_.push_back(p);
  }
  void onMarker(const visualization_msgs::Marker& m)
  {
    std::lock_guard<std::mutex> lock(m_);
    marker_frame_ = m.header.frame_id;
  }
  void onOdom(const nav_msgs::Odometry& o)
  {
    std::lock_guard<std::mutex> lock(m_);
    robot_ = {o.pose.pose.position.x, o.pose.pose.position.y};
    odom_stamps_.insert(o.header.stamp);
  }
  size_t poseCount()
  {
    std::lock_guard<std::mutex> lock(m_);
    return poses_.size();
  }
  Eigen::Vector2d chaser(size_t i)
  {
    std::lock_guard<std::mutex> lock(m_);
    return {poses_.at(i).pose.position.x, poses_.at(i).pose.position.y};
  }
  Eigen::Vector2d robot()
  {
    std::lock_guard<std::mutex> lock(m_);
    return robot_;
  }
  bool call(const char* service, pldm::Teleport& srv) { return ros::service::call(service, srv) && srv.response.success; }
  bool setSpeed(double v)
  {
    pldm::SetSpeed srv;
    srv.request.speed = v;
    EXPECT_TRUE(ros::service::call("/chaser/set_speed", srv));
    return srv.response.success;
  }

  ros::NodeHandle nh_;
  ros::Subscriber pose_sub_, marker_sub_, odom_sub_;
  std::mutex m_;
  std::vector<geometry_msgs::PoseStamped> poses_;
  std::set<ros::Time> odom_stamps_;
  std::string marker_frame_;
  Eigen::Vector2d robot_ = Eigen::Vector2d::Constant(std::numeric_limits<double>::quiet_NaN());
};

TEST_F(ChaserTest, CatchesARobotWithNoControllerThroughTheDoor)
{
  ASSERT_TRUE(setSpeed(0.0));  // hold still while the two are placed
  const Eigen::Vector2d robot_at = toMap({45.0, 50.0}), chaser_at = toMap({20.0, 50.0});
  pldm::Teleport tp;
  tp.request.pose = pose(robot_at.x(), robot_at.y());
  ASSERT_TRUE(call("/two_rooms_sim/teleport", tp)) << tp.response.message;
  tp.request.pose = pose(chaser_at.x(), chaser_at.y());
  ASSERT_TRUE(call("/chaser/reset", tp)) << tp.response.message;
  ASSERT_TRUE(waitFor([&] { return (robot() - robot_at).norm() < 1e-6; }, 3.0));
  const size_t first = poseCount() + 2;  // poses after the reset took effect
  ASSERT_TRUE(setSpeed(2.0));
  // The walls are between them: the shortest way is up through the door (rows 6 to 14, y >= 5.0 m) and down.
  const bool caught = waitFor([&] { return (chaser(poseCount() - 1) - robot_at).norm() < 1.4 * kMpp; }, 20.0);
  ASSERT_TRUE(caught) << "the chaser did not reach the still robot; last at " << chaser(poseCount() - 1).transpose();
  double highest = -1.0;
  for (size_t i = first; i < poseCount(); ++i)
    highest = std::max(highest, chaser(i).y());
  EXPECT_GT(highest, toMap({0.0, 14.0}).y()) << "the chaser must have gone through the door";
  std::lock_guard<std::mutex> lock(m_);
  EXPECT_EQ(marker_frame_, "map");
  EXPECT_EQ(poses_.back().header.frame_id, "map");
  // It steps once per simulator step: a moving chaser's pose carries the stamp of the odometry it answers.
  int answered = 0;
  for (size_t i = first; i < poses_.size(); ++i)
    answered += odom_stamps_.count(poses_[i].header.stamp) > 0 ? 1 : 0;
  EXPECT_GE(answered, static_cast<int>(poses_.size() - first) - 2) << "poses not paired with a simulator step";
}

TEST_F(ChaserTest, BadSpeedsAndPosesAreRefusedAndItRunsOn)
{
  for (double v : {std::nan(""), -1.0, 1e9})
    EXPECT_FALSE(setSpeed(v)) << v;
  pldm::Teleport tp;
  const Eigen::Vector2d in_wall = toMap({32.0, 40.0});
  tp.request.pose = pose(in_wall.x(), in_wall.y());
  EXPECT_FALSE(call("/chaser/reset", tp));
  EXPECT_NE(tp.response.message.find("wall"), std::string::npos) << tp.response.message;
  tp.request.pose = pose(1.0, 1.0, "odom_typo");
  EXPECT_FALSE(call("/chaser/reset", tp));
  EXPECT_TRUE(setSpeed(1.0));
  const size_t before = poseCount();
  EXPECT_TRUE(waitFor([&] { return poseCount() > before + 5; }, 3.0)) << "the chaser stopped publishing";
}

}  // namespace

int main(int argc, char** argv)
{
  return pldm_ros_test::runRosTests(argc, argv, "test_chaser", 2);
}
