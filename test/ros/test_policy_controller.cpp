// rostest of pldm_controller running a baseline policy (a small GCIQL) on two_rooms_sim: the status names the
// method, easy goals set through set_goal are reached, no planned path is published, and set_avoid_target is
// refused with a message naming the method.

#include "controller_test_fixture.h"

using pldm_ros_test::ControllerTest;
using pldm_ros_test::pose;
using pldm_ros_test::toMap;
using pldm_ros_test::waitFor;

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
    const Eigen::Vector2d start = toMap(spec.start), goal = toMap(spec.goal);
    teleport(start);
    const auto r = setGoal(pose(goal.x(), goal.y()));
    ASSERT_TRUE(r.success) << r.message;
    const size_t first = odomCount();
    bool reached = false;
    int steps = 0;
    waitFor(
        [&] {
          while (odomCount() > first + static_cast<size_t>(steps) && steps < kBudget && !reached)
          {
            ++steps;
            reached = (position(first + steps - 1) - goal).norm() < std::sqrt(2.0) * pldm_ros_test::kMpp;
          }
          return reached || steps >= kBudget;
        },
        kBudget / 10.0 + 20.0);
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
