// The ROS-free logic behind two_rooms_sim and pldm_bag_to_dataset: frame conversion, command validation, clamp,
// watchdog, teleport and rendering; and the state/action stream -> dataset join.

#include "pldm/envs/two_rooms/stream_dataset.h"
#include "pldm/envs/two_rooms/generator.h"
#include "pldm/envs/two_rooms/sim.h"
#include "robot_sim_test_util.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

namespace pldm
{
namespace env
{
namespace
{
TwoRoomsSimConfig config()
{
  TwoRoomsSimConfig c;
  c.frame.metres_per_pixel = 0.1;
  c.rate_hz = 10.0;
  c.max_step_px = 2.0;
  c.command_timeout_s = 0.5;
  return c;
}
}  // namespace

TEST(TwoRoomsFrame, MapAxesFollowRep103)
{
  TwoRoomsFrame f;
  f.metres_per_pixel = 0.1;
  // Pixel (0, 64) is the map origin; image rows grow down, map y grows north.
  EXPECT_TRUE(f.toMap({0.0, 64.0}).isApprox(Eigen::Vector2d(0.0, 0.0)));
  EXPECT_TRUE(f.toMap({10.0, 54.0}).isApprox(Eigen::Vector2d(1.0, 1.0)));
  EXPECT_TRUE(f.toPixel(f.toMap({12.5, 40.25})).isApprox(Eigen::Vector2d(12.5, 40.25)));
  // North at 1 m/s for 0.1 s = 1 px up = -1 row.
  EXPECT_TRUE(f.velocityToAction({0.0, 1.0}, 0.1).isApprox(Eigen::Vector2d(0.0, -1.0)));
  EXPECT_TRUE(f.actionToVelocity(f.velocityToAction({0.3, -0.7}, 0.1), 0.1).isApprox(Eigen::Vector2d(0.3, -0.7)));
}

TEST(TwoRoomsFrame, CheckPositionNamesTheProblem)
{
  TwoRoomsFrame f;
  EXPECT_EQ(f.checkPosition(f.toMap({16.0, 32.0})), "");
  EXPECT_EQ(f.checkPosition(f.toMap({32.0, 10.0})), "") << "the door is free space";
  EXPECT_NE(f.checkPosition({std::nan(""), 1.0}).find("not finite"), std::string::npos);
  EXPECT_NE(f.checkPosition({10.0, 3.0}).find("outside the map"), std::string::npos);
  EXPECT_NE(f.checkPosition(f.toMap({2.0, 30.0})).find("outside the map"), std::string::npos);
  EXPECT_NE(f.checkPosition(f.toMap({32.0, 40.0})).find("wall"), std::string::npos);
  f.metres_per_pixel = 0.0;
  EXPECT_THROW(f.validate(), std::invalid_argument);
}

TEST(TwoRoomsSim, StepsTheCommandAndTheWatchdogStopsIt)
{
  TwoRoomsSim sim(config());
  EXPECT_TRUE(sim.positionPx().isApprox(Eigen::Vector2d(16.0, 32.0)));
  auto info = sim.step(0.0);
  EXPECT_TRUE(info.watchdog_stopped) << "no command yet";
  EXPECT_TRUE(sim.positionPx().isApprox(Eigen::Vector2d(16.0, 32.0)));
  ASSERT_TRUE(sim.setCommand({0.5, 0.0}, 1.0).accepted);  // 0.5 m/s east = 0.5 px per step
  info = sim.step(1.1);
  EXPECT_FALSE(info.watchdog_stopped);
  EXPECT_TRUE(info.action.isApprox(Eigen::Vector2d(0.5, 0.0)));
  EXPECT_TRUE(sim.positionPx().isApprox(Eigen::Vector2d(16.5, 32.0)));
  EXPECT_TRUE(sim.lastVelocity().isApprox(Eigen::Vector2d(0.5, 0.0)));
  sim.step(1.5);  // 0.5 s old: still fresh
  EXPECT_NEAR(sim.positionPx().x(), 17.0, 1e-12);
  info = sim.step(1.51);  // older than the timeout
  EXPECT_TRUE(info.watchdog_stopped);
  EXPECT_NEAR(sim.positionPx().x(), 17.0, 1e-12);
  EXPECT_EQ(sim.lastVelocity().norm(), 0.0);
  EXPECT_EQ(sim.steps(), 4);
}

TEST(TwoRoomsSim, RejectsNonFiniteAndClampsLargeCommands)
{
  TwoRoomsSim sim(config());
  ASSERT_TRUE(sim.setCommand({0.1, 0.0}, 0.0).accepted);
  auto r = sim.setCommand({std::nan(""), 0.0}, 0.1);
  EXPECT_FALSE(r.accepted);
  EXPECT_NE(r.message.find("non-finite"), std::string::npos);
  r = sim.setCommand({0.0, std::numeric_limits<double>::infinity()}, 0.1);
  EXPECT_FALSE(r.accepted);
  auto info = sim.step(0.2);  // the last valid command stays
  EXPECT_TRUE(info.action.isApprox(Eigen::Vector2d(0.1, 0.0)));
  r = sim.setCommand({30.0, 40.0}, 0.3);  // 50 m/s: 50 px per step, bound 2 px
  EXPECT_TRUE(r.accepted);
  EXPECT_TRUE(r.clamped);
  info = sim.step(0.35);
  EXPECT_NEAR(info.action.norm(), 2.0, 1e-12);
  EXPECT_TRUE(info.action.normalized().isApprox(Eigen::Vector2d(0.6, -0.8)));  // direction kept
  EXPECT_NEAR(sim.config().maxSpeed(), 2.0, 1e-12);
}

TEST(TwoRoomsSim, TeleportResetAndRenderValidatePositions)
{
  TwoRoomsSim sim(config());
  const TwoRoomsFrame& f = sim.config().frame;
  EXPECT_THROW(sim.teleport({10.0, 3.0}), std::invalid_argument);
  EXPECT_THROW(sim.teleport(f.toMap({32.0, 40.0})), std::invalid_argument);
  EXPECT_THROW(sim.renderAt({std::nan(""), 0.0}), std::invalid_argument);
  sim.setCommand({0.5, 0.0}, 0.0);
  sim.teleport(f.toMap({48.0, 20.0}));
  EXPECT_TRUE(sim.positionPx().isApprox(Eigen::Vector2d(48.0, 20.0)));
  EXPECT_TRUE(sim.step(0.1).watchdog_stopped) << "teleport clears the command";
  const auto obs = sim.renderAt(f.toMap({20.0, 30.0}));
  ASSERT_EQ(static_cast<int64_t>(obs.size()), sim.observationSize());
  std::vector<uint8_t> expected(obs.size());
  renderObservation(f.geometry, {20.0, 30.0}, expected.data());
  EXPECT_EQ(obs, expected);
  EXPECT_TRUE(sim.positionPx().isApprox(Eigen::Vector2d(48.0, 20.0))) << "rendering must not move the robot";
  sim.reset();
  EXPECT_TRUE(sim.positionPx().isApprox(Eigen::Vector2d(16.0, 32.0)));
  auto bad = config();
  bad.start_px = {32.0, 40.0};
  EXPECT_THROW(TwoRoomsSim{bad}, std::invalid_argument);
  bad = config();
  bad.rate_hz = 0.0;
  EXPECT_THROW(TwoRoomsSim{bad}, std::invalid_argument);
}

TEST(TwoRoomsSim, AHugeCommandIsClampedWithItsDirectionKept)
{
  // 5e300 m/s overflows a plain norm; the clamp still moves the robot at the bound, north-east-ish.
  TwoRoomsSim sim(config());
  const auto r = test::expectAcceptedClamped(sim.setCommand({3e300, 4e300}, 1.0));
  EXPECT_NE(r.message.find("clamped a 5e+300 m/s command"), std::string::npos) << r.message;
  EXPECT_TRUE(sim.step(1.1).action.isApprox(Eigen::Vector2d(1.2, -1.6))) << "px, image rows down";
}

TEST(TwoRoomsSim, ClampsRejectsAndStopsThroughTheRobotSimInterface)
{
  TwoRoomsSim two_rooms(config());
  RobotSim& sim = two_rooms;  // what the generic simulator node sees
  test::expectIdleBeforeAnyCommand(sim, 10.0);

  // 50 m/s north-east-ish: clamped to the 2 m/s bound (2 px per step), direction kept.
  auto r = test::expectAcceptedClamped(sim.setCommand({30.0, 40.0}, 1.0));
  EXPECT_NE(r.message.find("clamped"), std::string::npos) << r.message;
  auto info = sim.step(1.1);
  EXPECT_FALSE(info.watchdog_stopped);
  EXPECT_TRUE(sim.appliedCommand().isApprox(Eigen::Vector2d(1.2, 1.6))) << "m/s, map frame";
  EXPECT_TRUE(sim.lastVelocity().isApprox(sim.appliedCommand()));
  EXPECT_TRUE(sim.positionMap().isApprox(Eigen::Vector2d(1.6 + 0.12, 3.2 + 0.16)));

  // NaN is refused and the clamped command stays in force.
  r = sim.setCommand({std::nan(""), 0.0}, 1.2);
  EXPECT_FALSE(r.accepted);
  EXPECT_NE(r.message.find("non-finite"), std::string::npos) << r.message;
  EXPECT_TRUE(sim.step(1.3).action.isApprox(Eigen::Vector2d(1.2, -1.6))) << "px, image rows down";

  // Past the timeout the watchdog holds the robot still.
  const Eigen::Vector2d p = sim.positionMap();
  info = sim.step(1.6);
  EXPECT_TRUE(info.watchdog_stopped);
  EXPECT_EQ(info.action.norm(), 0.0);
  EXPECT_EQ(sim.appliedCommand().norm(), 0.0);
  EXPECT_TRUE(sim.positionMap().isApprox(p));
  EXPECT_EQ(info.step, 4);

  EXPECT_THROW(sim.teleport({10.0, 3.0}), std::invalid_argument);
  sim.reset();
  EXPECT_TRUE(sim.positionMap().isApprox(Eigen::Vector2d(1.6, 3.2)));
  const ObservationSpec spec = sim.observationSpec();
  EXPECT_EQ(spec.channels, 2);
  EXPECT_EQ(spec.height, 65);
  EXPECT_EQ(static_cast<int64_t>(sim.observation().size()), spec.size());
  const std::vector<double> state = sim.state();  // the position in pixels
  ASSERT_EQ(state.size(), 2u);
  EXPECT_NEAR(state[0], 16.0, 1e-9);
  EXPECT_NEAR(state[1], 32.0, 1e-9);
  EXPECT_NE(sim.describe().find("65 px world"), std::string::npos) << sim.describe();
}

TEST(RandomWalkTeleop, HasTheGeneratorsStepStatisticsAndRestartsInFreeSpace)
{
  TwoRoomsFrame f;
  RandomWalkConfig c;
  c.reset_every = 5;
  c.seed = 3;
  RandomWalkTeleop t(f, 10.0, c);
  double sum = 0.0, sum_turn = 0.0;
  Eigen::Vector2d prev = t.nextVelocity();
  const int n = 2000;
  for (int i = 0; i < n; ++i)
  {
    const Eigen::Vector2d v = t.nextVelocity();
    const Eigen::Vector2d a = f.velocityToAction(v, 0.1);
    EXPECT_GE(a.norm(), 0.2 - 1e-9);
    EXPECT_LE(a.norm(), 1.8 + 1e-9);
    sum += a.norm();
    sum_turn += std::abs(std::remainder(std::atan2(v.y(), v.x()) - std::atan2(prev.y(), prev.x()), 2 * M_PI));
    prev = v;
  }
  EXPECT_NEAR(sum / n, 1.0, 0.05);
  EXPECT_LT(sum_turn / n, 0.6) << "kappa 5 keeps the heading persistent";
  EXPECT_TRUE(t.resetDue());
  for (int i = 0; i < 50; ++i)
    EXPECT_EQ(f.checkPosition(t.randomStart()), "");
  EXPECT_FALSE(t.resetDue());
  c.step_min = 3.0;
  EXPECT_THROW(RandomWalkTeleop(f, 10.0, c), std::invalid_argument);
}

TEST(TwoRoomsSim, ChannelLayoutConversionsRoundTrip)
{
  TwoRoomsSim sim(config());
  const auto chw = sim.observation();
  const auto hwc = toChannelsLast(chw.data(), 2, 65, 65);
  EXPECT_EQ(hwc[2 * (32 * 65 + 16)], chw[32 * 65 + 16]);  // agent at row 32, column 16
  EXPECT_EQ(hwc[2 * (32 * 65 + 16) + 1], chw[65 * 65 + 32 * 65 + 16]);
  EXPECT_EQ(toChannelsFirst(hwc.data(), 2, 65, 65), chw);
  const auto rgb = observationToRgb(chw.data(), 65, 65);
  EXPECT_EQ(rgb.size(), 65u * 65u * 3u);
  EXPECT_EQ(rgb[3 * (32 * 65 + 16)], 255);  // the agent is red
}

}  // namespace env

namespace data
{
TEST(StreamDataset, JoinsStatesAndActionsByStampAndSplitsAtBreaks)
{
  // States 0..4 with actions, state 5 without (a teleport follows), then 6..8 with actions except the last.
  std::vector<StampedPoint> states, actions;
  for (int i = 0; i < 9; ++i)
    states.push_back({i * 100, 10.f + i, 20.f});
  for (int i : {0, 1, 2, 3, 4, 6, 7})
    actions.push_back({i * 100, 1.f, 0.f});
  actions.push_back({12345, 5.f, 5.f});  // matches no state
  StreamDatasetStats st;
  const auto ds = datasetFromStream(states, actions, env::TwoRoomsGeometry(), StreamDatasetOptions(), &st);
  ASSERT_EQ(ds.numTrajectories(), 2);
  EXPECT_EQ(ds.length(0), 6);  // states 0..5
  EXPECT_EQ(ds.length(1), 3);  // states 6..8
  EXPECT_EQ(ds.actions[2 * 4], 1.f);
  EXPECT_EQ(ds.actions[2 * 5], 0.f) << "a trajectory's last action is unknown: zero";
  EXPECT_EQ(ds.locations[2 * 6], 16.f);
  EXPECT_EQ(st.unmatched_actions, 1);
  EXPECT_EQ(datasetGeometry(ds).img_size, 65) << "the geometry goes where datasetGeometry looks";
  EXPECT_TRUE(ds.metadata.at("generator").contains("geometry"));
}

TEST(StreamDataset, SplitsLongTrajectoriesGapsAndDropsShortOnes)
{
  std::vector<StampedPoint> states, actions;
  for (int i = 0; i < 10; ++i)
  {
    const int64_t t = i < 7 ? i * 100 : 2000 + i * 100;  // a lost stretch between states 6 and 7
    states.push_back({t, 10.f + i, 20.f});
    actions.push_back({t, 1.f, 0.f});
  }
  StreamDatasetOptions opt;
  opt.max_gap_s = 150e-9;
  opt.split_length = 4;
  opt.min_length = 2;
  StreamDatasetStats st;
  const auto ds = datasetFromStream(states, actions, env::TwoRoomsGeometry(), opt, &st);
  EXPECT_EQ(st.gaps, 1);
  // 7 rows -> 4 + 3, then 3 rows -> 3.
  ASSERT_EQ(ds.numTrajectories(), 3);
  EXPECT_EQ(ds.length(0), 4);
  EXPECT_EQ(ds.length(1), 3);
  EXPECT_EQ(ds.length(2), 3);
  EXPECT_EQ(ds.actions[2 * 6], 0.f) << "the action before the gap has no known result";
  EXPECT_THROW(datasetFromStream(states, actions, env::TwoRoomsGeometry(), {5, 4, 150e-9}), DataError);
}

TEST(StreamDataset, ALostStateMessageCutsTheTrajectory)
{
  // State 3's message was lost, but its action (stamp 300) arrived: 2 -> 4 must not be joined by action 2.
  std::vector<StampedPoint> states, actions;
  for (int i = 0; i < 7; ++i)
  {
    if (i != 3)
      states.push_back({i * 100, 10.f + i, 20.f});
    actions.push_back({i * 100, 1.f, 0.f});
  }
  StreamDatasetStats st;
  const auto ds = datasetFromStream(states, actions, env::TwoRoomsGeometry(), StreamDatasetOptions(), &st);
  EXPECT_EQ(st.lost_states, 1);
  ASSERT_EQ(ds.numTrajectories(), 2);
  EXPECT_EQ(ds.length(0), 3);  // states 0, 1, 2 (its action's result is lost: zero)
  EXPECT_EQ(ds.actions[2 * 2], 0.f);
  EXPECT_EQ(ds.length(1), 3);  // states 4, 5, 6
}

TEST(StreamDataset, RejectsNonFiniteAndEmptyStreams)
{
  std::vector<StampedPoint> states = {{0, 10.f, 20.f}, {100, std::nanf(""), 20.f}};
  EXPECT_THROW(datasetFromStream(states, {{0, 1.f, 0.f}}, env::TwoRoomsGeometry(), {}), DataError);
  EXPECT_THROW(datasetFromStream({}, {}, env::TwoRoomsGeometry(), {}), DataError);
  EXPECT_THROW(datasetFromStream({{0, 10.f, 20.f}}, {{0, std::nanf(""), 0.f}}, env::TwoRoomsGeometry(), {}), DataError);
}

}  // namespace data
}  // namespace pldm
