// PointMazeSim: the ROS-free core of the point_maze_sim node (layouts, command clipping, watchdog, teleport,
// rendering, the map frame).

#include "pldm/envs/point_maze/sim.h"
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
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
const char* kLayout = "OOOO/#O#O/#O#O/OOOO";  // eval_40 #4: row 1 is an open corridor

PointMazeSimConfig config()
{
  PointMazeSimConfig c;
  c.layout = MazeLayout::parse(kLayout);
  c.command_timeout_s = 0.5;
  return c;
}

/// Bytes where two frames differ.
int differingBytes(const std::vector<uint8_t>& a, const std::vector<uint8_t>& b)
{
  int n = 0;
  for (size_t i = 0; i < a.size(); ++i)
    n += a[i] != b[i];
  return n;
}
}  // namespace

TEST(PointMazeSim, MapFrameIsTheWorldFrameAndStartsAtTheFirstOpenCell)
{
  PointMazeSim sim(config());
  // Cell (1, 1) is centred at world (2, 2), i.e. qpos (0.8, 0.8).
  EXPECT_TRUE(sim.positionMap().isApprox(Eigen::Vector2d(2.0, 2.0), 1e-12));
  EXPECT_TRUE(mazeMapToQpos({2.0, 2.0}).isApprox(cellCentre({1, 1})));
  EXPECT_TRUE(mazeQposToMap(cellCentre({4, 3})).isApprox(Eigen::Vector2d(5.0, 4.0)));
  EXPECT_EQ(sim.velocity().norm(), 0.0);
  EXPECT_EQ(sim.observationSize(), 3 * 64 * 64);
  EXPECT_EQ(static_cast<int64_t>(sim.observation().size()), sim.observationSize());
}

TEST(PointMazeSim, CommandsAreClippedAndNonFiniteOnesRejected)
{
  PointMazeSim sim(config());
  auto r = sim.setCommand({0.5, -0.25}, 0.0);
  EXPECT_TRUE(r.accepted);
  EXPECT_FALSE(r.clamped);
  EXPECT_TRUE(sim.step(0.01).action.isApprox(Eigen::Vector2d(0.5, -0.25)));

  r = sim.setCommand({3.0, -7.0}, 0.02);
  EXPECT_TRUE(r.accepted);
  EXPECT_TRUE(r.clamped);
  EXPECT_NE(r.message.find("[-1, 1]"), std::string::npos) << r.message;
  EXPECT_TRUE(sim.step(0.03).action.isApprox(Eigen::Vector2d(1.0, -1.0))) << "per component, as d4rl";

  for (const Eigen::Vector2d& bad : {Eigen::Vector2d(kNaN, 0.0), Eigen::Vector2d(0.0, INFINITY)})
  {
    r = sim.setCommand(bad, 0.04);
    EXPECT_FALSE(r.accepted);
    EXPECT_NE(r.message.find("non-finite"), std::string::npos) << r.message;
  }
  // The rejected commands left the previous (clipped) one in place.
  EXPECT_TRUE(sim.step(0.05).action.isApprox(Eigen::Vector2d(1.0, -1.0)));
  EXPECT_TRUE(sim.velocity().allFinite());
}

TEST(PointMazeSim, AcceleratesAlongTheCommandInAnOpenCorridor)
{
  PointMazeSim sim(config());
  const Eigen::Vector2d p0 = sim.positionMap();
  for (int t = 0; t < 5; ++t)
  {
    sim.setCommand({0.0, 1.0}, 0.04 * t);  // +y: along row 1, the open corridor
    sim.step(0.04 * t + 0.01);
  }
  EXPECT_GT(sim.velocity().y(), 2.0);
  EXPECT_NEAR(sim.velocity().x(), 0.0, 1e-9);
  EXPECT_GT(sim.positionMap().y() - p0.y(), 0.3);
  EXPECT_NEAR(sim.positionMap().x(), p0.x(), 1e-9);
}

TEST(PointMazeSim, WatchdogBrakesToRestWhenCommandsStop)
{
  PointMazeSim sim(config());
  double now = 0.0;
  for (int t = 0; t < 4; ++t, now += 0.04)
  {
    sim.setCommand({0.0, 1.0}, now);
    EXPECT_FALSE(sim.step(now).watchdog_stopped);
  }
  const double v0 = sim.velocity().norm();
  ASSERT_GT(v0, 1.5);
  // Within the timeout the last command still applies.
  EXPECT_FALSE(sim.step(now + 0.3).watchdog_stopped);
  // Past it the agent is braked: the velocity falls to rest within a few steps, without reversing.
  double t = now + 0.6;
  for (int k = 0; k < 10; ++k, t += 0.04)
  {
    const auto info = sim.step(t);
    EXPECT_TRUE(info.watchdog_stopped);
    EXPECT_GE(sim.velocity().y(), -0.2);
  }
  EXPECT_LT(sim.velocity().norm(), 0.05) << "from " << v0;
  const Eigen::Vector2d rest = sim.positionMap();
  sim.step(t);
  EXPECT_LT((sim.positionMap() - rest).norm(), 0.01) << "held still";
  // Without any command the agent stays where it is.
  PointMazeSim idle(config());
  const Eigen::Vector2d p = idle.positionMap();
  EXPECT_TRUE(idle.step(0.0).watchdog_stopped);
  EXPECT_TRUE(idle.positionMap().isApprox(p));
}

TEST(PointMazeSim, TeleportChecksTheLayoutAndStopsTheAgent)
{
  PointMazeSim sim(config());
  sim.setCommand({1.0, 0.0}, 0.0);
  sim.step(0.01);
  sim.teleport({5.0, 5.0});  // cell (4, 4): open
  EXPECT_TRUE(sim.positionMap().isApprox(Eigen::Vector2d(5.0, 5.0)));
  EXPECT_EQ(sim.velocity().norm(), 0.0);
  EXPECT_EQ(sim.steps(), 0);
  EXPECT_TRUE(sim.step(0.02).watchdog_stopped) << "the command was cleared";

  auto expectRejected = [&](const Eigen::Vector2d& p, const std::string& words) {
    try
    {
      sim.teleport(p);
      ADD_FAILURE() << "teleport to (" << p.x() << ", " << p.y() << ") was accepted";
    }
    catch (const std::invalid_argument& e)
    {
      EXPECT_NE(std::string(e.what()).find(words), std::string::npos) << e.what();
    }
  };
  expectRejected({3.0, 2.0}, "wall cell (2, 1)");       // row 2 = "##O#O#": (2, 1) is a wall
  expectRejected({1.0, 1.0}, "wall cell (0, 0)");       // the border
  expectRejected({9.0, 2.0}, "outside");
  expectRejected({kNaN, 2.0}, "not finite");
  expectRejected({2.45, 2.0}, "agent radius");          // in open cell (1, 1), 0.05 m from wall cell (2, 1)
  EXPECT_TRUE(sim.positionMap().isApprox(Eigen::Vector2d(5.0, 5.0))) << "a rejected teleport does not move it";
}

TEST(PointMazeSim, RendersAtAPoseWithoutMovingAndLoadsLayouts)
{
  PointMazeSim sim(config());
  const auto here = sim.observation();
  const auto there = sim.renderAt({2.0, 4.0});
  EXPECT_GT(differingBytes(here, there), 0);
  EXPECT_EQ(differingBytes(here, sim.renderAt(sim.positionMap())), 0);
  EXPECT_TRUE(sim.positionMap().isApprox(Eigen::Vector2d(2.0, 2.0)));
  EXPECT_THROW(sim.renderAt({3.0, 2.0}), std::invalid_argument);

  const auto other = MazeLayout::parse("#O##/OOOO/OO#O/OO#O");  // eval_40 #0
  sim.loadLayout(other);
  EXPECT_EQ(sim.layout().compact(), other.compact());
  EXPECT_TRUE(sim.positionMap().isApprox(mazeQposToMap(cellCentre(other.openCells().front()))));
  EXPECT_GT(differingBytes(here, sim.observation()), 0);

  // A configured start is kept where it fits and replaced where it does not.
  auto c = config();
  c.start = {2.0, 4.0};
  PointMazeSim s2(c);
  EXPECT_TRUE(s2.positionMap().isApprox(Eigen::Vector2d(2.0, 4.0)));
  s2.loadLayout(MazeLayout::parse("O###/O###/OOO#/#OOO"));  // (1, 3) is a wall there
  EXPECT_TRUE(s2.positionMap().isApprox(Eigen::Vector2d(2.0, 2.0)));
}

TEST(PointMazeSim, ClipsRejectsAndBrakesThroughTheRobotSimInterface)
{
  PointMazeSim maze(config());
  RobotSim& sim = maze;  // what the generic simulator node sees
  test::expectIdleBeforeAnyCommand(sim, 25.0);

  // +y along the open corridor of row 1, clipped per component to [-1, 1].
  auto r = test::expectAcceptedClamped(sim.setCommand({0.0, 3.0}, 1.0));
  for (int k = 0; k < 3; ++k)
    EXPECT_FALSE(sim.step(1.0 + 0.04 * k).watchdog_stopped);
  EXPECT_TRUE(sim.appliedCommand().isApprox(Eigen::Vector2d(0.0, 1.0)));
  EXPECT_TRUE(sim.lastVelocity().isApprox(maze.velocity())) << "odometry reports qvel";
  EXPECT_GT(sim.lastVelocity().y(), 1.5);

  // NaN is refused and the clipped command stays in force.
  r = sim.setCommand({kNaN, 0.0}, 1.1);
  EXPECT_FALSE(r.accepted);
  EXPECT_NE(r.message.find("non-finite"), std::string::npos) << r.message;
  EXPECT_TRUE(sim.step(1.12).action.isApprox(Eigen::Vector2d(0.0, 1.0)));

  // Past the timeout the watchdog brakes: the applied control opposes the motion.
  const auto info = sim.step(1.6);
  EXPECT_TRUE(info.watchdog_stopped);
  EXPECT_LT(sim.appliedCommand().y(), 0.0);
  EXPECT_EQ(info.step, 6);

  EXPECT_THROW(sim.teleport({3.0, 2.0}), std::invalid_argument);
  sim.reset();
  EXPECT_TRUE(sim.positionMap().isApprox(Eigen::Vector2d(2.0, 2.0), 1e-12));
  EXPECT_EQ(sim.lastVelocity().norm(), 0.0);
  const ObservationSpec spec = sim.observationSpec();
  EXPECT_EQ(spec.channels, 3);
  EXPECT_EQ(spec.height, 64);
  EXPECT_EQ(static_cast<int64_t>(sim.observation().size()), spec.size());
  EXPECT_EQ(sim.state().size(), 4u);
  EXPECT_NE(sim.describe().find("layout " + MazeLayout::parse(kLayout).compact()), std::string::npos)
      << sim.describe();
}

TEST(PointMazeSim, BadLayoutsAndConfigsAreNamed)
{
  EXPECT_THROW(MazeLayout::parse("OOOO/#O#O/#X#O/OOOO"), LayoutError);
  EXPECT_THROW(MazeLayout::parse("OOOO/####/####/OOOO"), LayoutError) << "not connected";
  auto c = config();
  c.rate_hz = 0.0;
  EXPECT_THROW(PointMazeSim{c}, std::invalid_argument);
  c = config();
  c.command_timeout_s = kNaN;
  EXPECT_THROW(PointMazeSim{c}, std::invalid_argument);
  c = config();
  c.start = {3.0, 2.0};
  try
  {
    PointMazeSim s(c);
    ADD_FAILURE() << "a start in a wall was accepted";
  }
  catch (const std::invalid_argument& e)
  {
    EXPECT_NE(std::string(e.what()).find("start: "), std::string::npos) << e.what();
  }

  const std::string dir = std::string(PLDM_SOURCE_DIR) + "/config/point_maze/layouts";
  EXPECT_EQ(shippedLayout(dir, "eval_40", 4).compact(), kLayout);
  EXPECT_EQ(shippedLayout(dir, "train_5", 0).compact(), loadLayoutFile(dir + "/train_5.yaml").front().compact());
  try
  {
    shippedLayout(dir, "eval_40", 40);
    ADD_FAILURE() << "index 40 of 40 accepted";
  }
  catch (const std::invalid_argument& e)
  {
    EXPECT_NE(std::string(e.what()).find("0..39"), std::string::npos) << e.what();
  }
  EXPECT_THROW(shippedLayout(dir, "eval_40", -1), std::invalid_argument);
  try
  {
    shippedLayout(dir, "nope", 0);
    ADD_FAILURE() << "an unknown set accepted";
  }
  catch (const std::invalid_argument& e)
  {
    EXPECT_NE(std::string(e.what()).find("train_5"), std::string::npos) << "lists the sets: " << e.what();
  }
}

}  // namespace env
}  // namespace pldm
