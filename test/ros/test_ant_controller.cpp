// rostest of ant_umaze_sim and pldm_controller with a small Ant model (the pldm_ros_ant_test_model ctest fixture):
// the controller observes the robot through joint_states and odom, takes a goal pose through set_goal, and commands
// 8 efforts on effort_cmd, which the simulator applies; a goal in a wall is refused by name.

#include "test_util.h"

#include <gtest/gtest.h>
#include <pldm/ControllerStatus.h>
#include <pldm/SetGoal.h>
#include <ros/ros.h>
#include <std_msgs/Float64MultiArray.h>
#include <std_srvs/Trigger.h>

#include <cmath>
#include <mutex>
#include <vector>

using pldm_ros_test::pose;
using pldm_ros_test::waitFor;

namespace
{
class AntControllerTest : public ::testing::Test
{
protected:
  void SetUp() override
  {
    effort_sub_ = nh_.subscribe("effort_cmd", 100, &AntControllerTest::onEffort, this);
    applied_sub_ = nh_.subscribe("applied_effort", 100, &AntControllerTest::onApplied, this);
    status_sub_ = nh_.subscribe("/pldm_controller/status", 100, &AntControllerTest::onStatus, this);
    for (const char* s : {"/pldm_controller/set_goal", "/pldm_controller/clear_goal", "/ant_umaze_sim/teleport"})
      ASSERT_TRUE(ros::service::waitForService(s, ros::Duration(60))) << s;
    ASSERT_TRUE(waitFor([&] { return status().model_loaded; }, 60.0)) << "the controller did not load the Ant model";
  }
  void TearDown() override
  {
    std_srvs::Trigger t;
    ros::service::call("/pldm_controller/clear_goal", t);
    effort_sub_.shutdown();
    applied_sub_.shutdown();
    status_sub_.shutdown();
  }
  void onEffort(const std_msgs::Float64MultiArray& m)
  {
    std::lock_guard<std::mutex> lock(m_);
    efforts_.push_back(m.data);
  }
  void onApplied(const std_msgs::Float64MultiArray& m)
  {
    std::lock_guard<std::mutex> lock(m_);
    applied_.push_back(m.data);
  }
  void onStatus(const pldm::ControllerStatus& s)
  {
    std::lock_guard<std::mutex> lock(m_);
    status_ = s;
  }
  pldm::ControllerStatus status()
  {
    std::lock_guard<std::mutex> lock(m_);
    return status_;
  }
  size_t effortCount()
  {
    std::lock_guard<std::mutex> lock(m_);
    return efforts_.size();
  }
  bool appliedNonZero()
  {
    std::lock_guard<std::mutex> lock(m_);
    for (const auto& a : applied_)
      for (double v : a)
        if (v != 0.0)
          return true;
    return false;
  }

  ros::NodeHandle nh_;
  ros::Subscriber effort_sub_, applied_sub_, status_sub_;
  std::mutex m_;
  std::vector<std::vector<double>> efforts_, applied_;
  pldm::ControllerStatus status_;
};

TEST_F(AntControllerTest, ASetGoalDrivesTheMotors)
{
  pldm::SetGoal goal;
  goal.request.goal = pose(8.0, 0.0);
  ASSERT_TRUE(ros::service::call("/pldm_controller/set_goal", goal));
  ASSERT_TRUE(goal.response.success) << goal.response.message;
  ASSERT_TRUE(waitFor([&] { return effortCount() >= 5; }, 30.0))
      << "no effort commands; controller: " << status().last_error;
  {
    std::lock_guard<std::mutex> lock(m_);
    for (const auto& e : efforts_)
    {
      ASSERT_EQ(e.size(), 8u);
      for (double v : e)
      {
        EXPECT_TRUE(std::isfinite(v));
        EXPECT_LE(std::abs(v), 1.0);
      }
    }
  }
  EXPECT_TRUE(waitFor([&] { return appliedNonZero(); }, 10.0)) << "the simulator applied no command";
  EXPECT_EQ(status().last_error, "");
}

TEST_F(AntControllerTest, AGoalInAWallIsRefused)
{
  pldm::SetGoal goal;
  goal.request.goal = pose(4.0, 4.0);
  ASSERT_TRUE(ros::service::call("/pldm_controller/set_goal", goal));
  EXPECT_FALSE(goal.response.success);
  EXPECT_NE(goal.response.message.find("in a wall"), std::string::npos) << goal.response.message;
  goal.request.goal = pose(30.0, 0.0);
  ASSERT_TRUE(ros::service::call("/pldm_controller/set_goal", goal));
  EXPECT_FALSE(goal.response.success);
  EXPECT_NE(goal.response.message.find("outside the maze"), std::string::npos) << goal.response.message;
}

}  // namespace

int main(int argc, char** argv)
{
  return pldm_ros_test::runRosTests(argc, argv, "test_ant_controller", 1);
}
