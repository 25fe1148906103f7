// rostest of pldm_controller driving two_rooms_sim: goals are reached through set_goal within the step budget;
// bad goals and bad checkpoints are rejected while control goes on; clear_goal and dynamic_reconfigure work.

#include "controller_test_fixture.h"

using pldm_ros_test::ControllerTest;
using pldm_ros_test::kMpp;
using pldm_ros_test::pose;
using pldm_ros_test::toMap;
using pldm_ros_test::waitFor;

namespace
{

TEST_F(ControllerTest, ReachesEasyGoalsWithinTheStepBudget)
{
  // Easy Two-Rooms episodes (start and goal near the door), 50 steps each, as pldm_eval's easy level.
  pldm::env::TwoRoomsGeometry g;
  pldm::Rng rng(42);
  const int kEpisodes = 3, kBudget = 50;
  int successes = 0;
  for (int e = 0; e < kEpisodes; ++e)
  {
    const auto spec = pldm::env::sampleEpisode(g, "easy", rng);
    int steps = 0;
    const bool reached = driveToGoal(toMap(spec.start), toMap(spec.goal), kBudget, &steps);
    ROS_INFO("episode %d: start (%.1f, %.1f) px, goal (%.1f, %.1f) px: %s after %d steps", e, spec.start.x(),
             spec.start.y(), spec.goal.x(), spec.goal.y(), reached ? "reached" : "missed", steps);
    successes += reached ? 1 : 0;
    const auto st = lastStatus();
    EXPECT_EQ(st.mode, pldm::ControllerStatus::MODE_GOAL);
    EXPECT_EQ(st.samples, 300);
    EXPECT_TRUE(std::isfinite(st.latent_distance));
    EXPECT_TRUE(std::isfinite(st.probe_distance)) << "the fixture model has a probe";
    EXPECT_GT(st.replan_ms, 0.0);
    EXPECT_TRUE(st.last_error.empty()) << st.last_error;
    std_srvs::Trigger clear;
    ASSERT_TRUE(ros::service::call("/pldm_controller/clear_goal", clear));
  }
  EXPECT_EQ(successes, kEpisodes) << "the small model reaches easy goals ~100 % of the time in pldm_eval";
  std::lock_guard<std::mutex> lock(m_);
  EXPECT_GT(path_poses_, 1u) << "no planned path was published";
  EXPECT_GT(markers_, 1u) << "no rollout markers were published with visualize:=true";
}

TEST_F(ControllerTest, RejectsBadGoals)
{
  auto r = setGoal(pose(std::nan(""), 3.0));
  EXPECT_FALSE(r.success);
  EXPECT_NE(r.message.find("not finite"), std::string::npos) << r.message;
  r = setGoal(pose(10.0, 3.0));
  EXPECT_FALSE(r.success);
  EXPECT_NE(r.message.find("outside the map"), std::string::npos) << r.message;
  r = setGoal(pose(3.2, 2.4));
  EXPECT_FALSE(r.success);
  EXPECT_NE(r.message.find("wall"), std::string::npos) << r.message;
  r = setGoal(pose(1.6, 3.2, "nowhere"));
  EXPECT_FALSE(r.success);
  EXPECT_NE(r.message.find("frame `nowhere`, which tf cannot transform into `map`"), std::string::npos) << r.message;
  // All-zero goal images: the wrong encoding, the wrong size, and the right size with no robot in the agent channel.
  struct BadImage
  {
    const char* encoding;
    uint32_t side, step;
    const char* error;
  };
  for (const BadImage& b : {BadImage{"mono8", 65, 65, "8UC2"}, BadImage{"8UC2", 32, 64, "32x32"},
                            BadImage{"8UC2", 65, 130, "empty"}})
  {
    SCOPED_TRACE(b.error);
    sensor_msgs::Image wrong;
    wrong.encoding = b.encoding;
    wrong.width = wrong.height = b.side;
    wrong.step = b.step;
    wrong.data.assign(b.side * b.step, 0);
    r = setGoal(pose(1.6, 3.2), wrong);
    EXPECT_FALSE(r.success);
    EXPECT_NE(r.message.find(b.error), std::string::npos) << r.message;
  }
  const size_t n = statusCount();
  EXPECT_TRUE(waitFor([&] { return statusCount() > n + 2; }, 5.0)) << "the controller stopped after bad goals";
  EXPECT_EQ(lastStatus().mode, pldm::ControllerStatus::MODE_IDLE);
}

TEST_F(ControllerTest, ASecondObservationPublisherIsNamedInTheStatus)
{
  EXPECT_TRUE(waitFor([&] { return statusCount() > 0; }, 5.0));
  EXPECT_EQ(lastStatus().warning, "");
  {
    ros::Publisher second = nh_.advertise<sensor_msgs::Image>("observation", 1);
    EXPECT_TRUE(waitFor([&] { return lastStatus().warning.find("2 publishers on") != std::string::npos; }, 10.0))
        << lastStatus().warning;
  }
  EXPECT_TRUE(waitFor([&] { return lastStatus().warning.empty(); }, 10.0)) << lastStatus().warning;
}

TEST_F(ControllerTest, GoalsInAnyTfFrameAreTransformedIntoTheMap)
{
  // odom is the simulator's identity child of map: the same goal, accepted.
  const auto r = setGoal(pose(1.6, 3.2, "odom"));
  EXPECT_TRUE(r.success) << r.message;
  EXPECT_TRUE(waitFor([&] { return lastStatus().mode == pldm::ControllerStatus::MODE_GOAL; }, 5.0));
}

TEST_F(ControllerTest, BadCheckpointsAreRejectedAndControlGoesOn)
{
  teleport(toMap({16.0, 32.0}));
  ASSERT_TRUE(setGoal(pose(toMap({48.0, 32.0}).x(), toMap({48.0, 32.0}).y())).success);  // the other room
  ASSERT_TRUE(waitFor([&] { return cmdCount() > 3; }, 10.0));

  auto r = load("/nonexistent/checkpoint.pt");
  EXPECT_FALSE(r.success);
  EXPECT_NE(r.message.find("no such checkpoint"), std::string::npos) << r.message;
  const std::string dir = (std::filesystem::temp_directory_path() / "pldm_ros_test_bad").string();
  std::filesystem::create_directories(dir);
  const std::string garbage = dir + "/garbage.pt", truncated = dir + "/truncated.pt";
  std::ofstream(garbage) << "this is not a checkpoint";
  {
    std::ifstream in(checkpoint_, std::ios::binary);
    std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    ASSERT_GT(bytes.size(), 1000u);
    std::ofstream(truncated, std::ios::binary) << bytes.substr(0, bytes.size() / 2);
  }
  for (const auto& bad : {garbage, truncated})
  {
    const size_t cmds_before = cmdCount();
    r = load(bad);
    EXPECT_FALSE(r.success) << bad;
    EXPECT_NE(r.message.find("not loaded"), std::string::npos) << r.message;
    EXPECT_TRUE(waitFor([&] { return cmdCount() > cmds_before + 3; }, 5.0)) << "control stopped after " << bad;
  }
  const auto st = lastStatus();
  EXPECT_EQ(st.checkpoint, checkpoint_) << "the previous model must stay";
  EXPECT_EQ(st.mode, pldm::ControllerStatus::MODE_GOAL);
  EXPECT_TRUE(st.last_error.empty()) << st.last_error;

  // A good checkpoint swaps in while the goal stays active, and the response carries the config summary.
  const size_t cmds_before = cmdCount();
  r = load(checkpoint_);
  EXPECT_TRUE(r.success) << r.message;
  EXPECT_NE(r.config_summary.find("\"model\""), std::string::npos) << r.config_summary;
  EXPECT_NE(r.config_summary.find("fast_cnn"), std::string::npos) << r.config_summary;
  EXPECT_TRUE(waitFor([&] { return cmdCount() > cmds_before + 3; }, 5.0));
  EXPECT_EQ(lastStatus().mode, pldm::ControllerStatus::MODE_GOAL);
}

TEST_F(ControllerTest, ClearGoalStopsCommandsAndReconfigureApplies)
{
  teleport(toMap({16.0, 32.0}));
  ASSERT_TRUE(setGoal(pose(toMap({20.0, 20.0}).x(), toMap({20.0, 20.0}).y())).success);
  ASSERT_TRUE(waitFor([&] { return cmdCount() > 2; }, 10.0));

  dynamic_reconfigure::Reconfigure rc;
  dynamic_reconfigure::IntParameter samples;
  samples.name = "num_samples";
  samples.value = 120;
  rc.request.config.ints.push_back(samples);
  ASSERT_TRUE(ros::service::call("/pldm_controller/set_parameters", rc));
  EXPECT_TRUE(waitFor([&] { return lastStatus().samples == 120; }, 5.0)) << "samples did not change";
  const size_t c0 = cmdCount();
  EXPECT_TRUE(waitFor([&] { return cmdCount() > c0 + 2; }, 5.0)) << "control stopped after reconfigure";
  samples.value = 300;
  rc.request.config.ints = {samples};
  ASSERT_TRUE(ros::service::call("/pldm_controller/set_parameters", rc));

  std_srvs::Trigger clear;
  ASSERT_TRUE(ros::service::call("/pldm_controller/clear_goal", clear));
  ASSERT_TRUE(waitFor([&] { return lastStatus().mode == pldm::ControllerStatus::MODE_IDLE; }, 3.0));
  ros::WallDuration(0.3).sleep();
  const size_t after = cmdCount();
  ros::WallDuration(1.0).sleep();
  EXPECT_EQ(cmdCount(), after) << "cmd_vel kept coming after clear_goal";
  std::lock_guard<std::mutex> lock(m_);
  EXPECT_EQ(cmds_.back().linear.x, 0.0) << "the last command after clear_goal must be a stop";
  EXPECT_EQ(cmds_.back().linear.y, 0.0);
}

TEST_F(ControllerTest, AvoidTargetDrivesTheRobotAwayAndFollowsATopic)
{
  const Eigen::Vector2d start = toMap({20.0, 30.0}), target = toMap({23.0, 30.0});
  teleport(start);
  pldm::SetAvoidTarget srv;
  srv.request.target = pose(target.x(), target.y());
  srv.request.target_topic = "/test_avoid_target";
  ros::Publisher target_pub = nh_.advertise<geometry_msgs::PoseStamped>("/test_avoid_target", 1);
  ASSERT_TRUE(ros::service::call("/pldm_controller/set_avoid_target", srv));
  ASSERT_TRUE(srv.response.success) << srv.response.message;
  ASSERT_TRUE(waitFor([&] { return lastStatus().mode == pldm::ControllerStatus::MODE_AVOID; }, 3.0));
  ASSERT_TRUE(waitFor([&] { return target_pub.getNumSubscribers() > 0; }, 5.0)) << "the target topic is not followed";
  const size_t first = odomCount();
  ASSERT_TRUE(waitFor([&] { return odomCount() > first + 25; }, 10.0));
  const double d = (position(odomCount() - 1) - target).norm();
  EXPECT_GT(d, 0.3 + 0.2) << "the robot did not move away from the target (start 0.3 m from it)";
  // A moving target: the controller keeps its task and keeps commanding.
  for (int i = 0; i < 5; ++i)
  {
    target_pub.publish(pose(target.x() + 0.05 * i, target.y()));
    ros::WallDuration(0.1).sleep();
  }
  const auto st = lastStatus();
  EXPECT_EQ(st.mode, pldm::ControllerStatus::MODE_AVOID);
  EXPECT_TRUE(st.last_error.empty()) << st.last_error;
  EXPECT_GT(st.steps, 20) << "a moving target must not restart the task";
  // A target topic that falls silent stops the commands, with the reason in the status, until it speaks again.
  EXPECT_TRUE(waitFor([&] { return lastStatus().last_error.find("silent") != std::string::npos; }, 3.0))
      << lastStatus().last_error;
  const size_t cmds_when_silent = cmdCount();
  ros::WallDuration(0.5).sleep();
  EXPECT_LE(cmdCount(), cmds_when_silent + 1) << "commands went on while the target topic was silent";
  EXPECT_TRUE(waitFor(
      [&] {
        target_pub.publish(pose(target.x(), target.y()));
        return lastStatus().last_error.empty();
      },
      3.0))
      << lastStatus().last_error;
  srv.request.target = pose(std::nan(""), 1.0);
  ASSERT_TRUE(ros::service::call("/pldm_controller/set_avoid_target", srv));
  EXPECT_FALSE(srv.response.success);
}

}  // namespace

int main(int argc, char** argv)
{
  return pldm_ros_test::runRosTests(argc, argv, "test_controller", 2);
}
