// rostest of pldm_controller running a baseline policy (a small GCIQL) on two_rooms_sim: the status names the
// method, easy goals set through set_goal are reached, no planned path is published, and set_avoid_target is
// refused with a message naming the method.

#include "controller_test_fixture.h"

using pldm_ros_test::ControllerTest;
using pldm_ros_test::pose;
using pldm_ros_test::toMap;

namespace
{
TEST_F(ControllerTest, APolicyReachesEasyGoalsAndRefusesAvoidance)
{
  const auto st0 = lastStatus();
  EXPECT_EQ(st0.method, "gciql");
  pldm::env::TwoRoomsGeometry g;
  pldm::Rng rng(7);
  const int kEpisodes = 4, kBudget = 60;
  int successes = 0;
  for (int e = 0; e < kEpisodes; ++e)
  {
    const auto spec = pldm::env::sampleEpisode(g, "easy", rng);
    int steps = 0;
    const bool reached = driveToGoal(toMap(spec.start), toMap(spec.goal), kBudget, &steps);
    ROS_INFO("episode %d: %s after %d steps", e, reached ? "reached" : "missed", steps);
    successes += reached ? 1 : 0;
    const auto st = lastStatus();
    EXPECT_EQ(st.mode, pldm::ControllerStatus::MODE_GOAL);
    EXPECT_TRUE(st.last_error.empty()) << st.last_error;
    EXPECT_GT(st.replan_ms, 0.0) << "a policy's forward pass is its decision latency";
    std_srvs::Trigger clear;
    ASSERT_TRUE(ros::service::call("/pldm_controller/clear_goal", clear));
  }
  EXPECT_GE(successes, kEpisodes - 1) << "the fixture's GCIQL reaches easy goals ~100 % of the time in pldm_eval";
  {
    std::lock_guard<std::mutex> lock(m_);
    EXPECT_EQ(path_poses_, 0u) << "a policy has no planned path";
  }
  pldm::SetAvoidTarget avoid;
  avoid.request.target = pose(2.0, 3.0);
  ASSERT_TRUE(ros::service::call("/pldm_controller/set_avoid_target", avoid));
  EXPECT_FALSE(avoid.response.success);
  EXPECT_NE(avoid.response.message.find("gciql"), std::string::npos) << avoid.response.message;
}

}  // namespace

int main(int argc, char** argv)
{
  return pldm_ros_test::runRosTests(argc, argv, "test_policy_controller", 2);
}
