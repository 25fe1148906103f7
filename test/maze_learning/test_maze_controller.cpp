// MpcController with a Diverse-PointMaze checkpoint (the core of pldm_controller for the maze): the maze's MpcEnv
// (units, map frame, commands), ticks with the velocity as proprio input, re-planning every 4 steps, bad inputs, and
// a swap between a Two-Rooms and a maze checkpoint. Planning quality is the rostest's business (a trained model).

#include "pldm/envs/point_maze/sim.h"
#include "pldm/envs/two_rooms/env.h"
#include "pldm/envs/point_maze/entry.h"
#include "pldm/control/mpc_controller.h"
#include "pldm/train/checkpoint.h"
#include "../learning/model_test_util.h"
#include "test_util.h"

#include <gtest/gtest.h>

#include <cmath>

namespace pldm
{
namespace
{
std::string saveMazeModel(const std::string& path)
{
  const model::ModelConfig mc = test::tinyMazeModelConfig();
  torch::manual_seed(0);
  auto m = model::makeWorldModel(mc);
  train::CheckpointMeta meta;
  meta.env = "point_maze";
  meta.normalizer = data::Normalizer::identity();
  meta.config = {{"name", "random_maze"},
                 {"model", mc.toJson()},
                 {"maze", {{"physics", env::PointMazePhysics().toJson()}, {"camera", env::MazeCameraConfig().toJson()}}}};
  train::saveCheckpoint(path, m, nullptr, nullptr, meta);
  return path;
}

std::string saveTwoRoomsModel(const std::string& path)
{
  const model::ModelConfig mc = test::tinyTwoRoomsModelConfig();
  auto m = model::makeWorldModel(mc);
  train::CheckpointMeta meta;
  meta.config = {{"model", mc.toJson()}, {"geometry", env::TwoRoomsGeometry().toJson()}};
  train::saveCheckpoint(path, m, nullptr, nullptr, meta);
  return path;
}

control::MpcSettings mazeSettings()
{
  control::MpcSettings s;
  s.planner.num_samples = 32;
  s.horizon = 8;
  s.replan_every = 4;
  s.planner.lambda = 0.0025;
  s.planner.warm_start = "reference";
  return s;
}
}  // namespace

TEST(MazeMpcEnv, UnitsFrameAndCommands)
{
  const envs::PointMazeMpcEnv e(64, 0.5);
  EXPECT_EQ(e.observationSize(), 3 * 64 * 64);
  EXPECT_EQ(e.proprioDim(), 2);
  EXPECT_EQ(e.commandKind(), plan::CommandKind::kAcceleration);
  EXPECT_TRUE(e.mapToEnv({2.0, 4.0}).isApprox(env::mazeMapToQpos({2.0, 4.0})));
  EXPECT_TRUE(e.envToMap(env::cellCentre({1, 3})).isApprox(Eigen::Vector2d(2.0, 4.0)));
  EXPECT_DOUBLE_EQ(e.defaultGoalTolerance(), 0.5);
  EXPECT_TRUE(e.checkPosition({2.0, 4.0}).empty());
  EXPECT_NE(e.checkPosition({1.2, 4.0}).find("outside"), std::string::npos);
  EXPECT_NE(e.checkPosition({NAN, 4.0}).find("not finite"), std::string::npos);
  EXPECT_EQ(e.actionToCommand({0.3, -2.0}), (std::vector<double>{0.3, -1.0}));
  EXPECT_FALSE(e.checkTarget(std::vector<uint8_t>(3 * 64 * 64, 7)).empty()) << "a uniform image is no goal";
  std::vector<float> x(3 * 64 * 64);
  const auto obs = e.sampleObservation();
  e.modelInput(obs.data(), x.data());
  EXPECT_EQ(x[0], static_cast<float>(obs[0])) << "raw pixels (identity normaliser)";
}

TEST(MazeMpcController, TicksWithTheVelocityAndReplansEveryFourSteps)
{
  test::TempDir dir;
  control::MpcController c(mazeSettings());
  std::string summary;
  const auto r = c.loadCheckpoint(saveMazeModel(dir.file("maze.pt")), &summary);
  ASSERT_TRUE(r.success) << r.message;
  ASSERT_TRUE(c.env());
  EXPECT_EQ(c.env()->name(), "point_maze");
  EXPECT_EQ(c.observationSize(), 3 * 64 * 64);
  EXPECT_EQ(nlohmann::json::parse(summary).at("env"), "point_maze");

  env::PointMazeSimConfig sc;
  env::PointMazeSim sim(sc);
  const Eigen::Vector2d goal(2.0, 4.0);
  const Eigen::Vector2d goal_q = c.env()->mapToEnv(goal);
  ASSERT_TRUE(c.setGoal(sim.renderAt(goal), std::array<double, 2>{goal_q.x(), goal_q.y()}).success);

  std::vector<bool> replans;
  for (int t = 0; t < 9; ++t)
  {
    const auto obs = sim.observation();
    const Eigen::Vector2d v = sim.velocity();
    const auto out = c.tick(obs.data(), obs.size(), {static_cast<float>(v.x()), static_cast<float>(v.y())});
    ASSERT_TRUE(out.active) << out.error;
    replans.push_back(out.replanned);
    EXPECT_LE(std::abs(out.command[0]), 1.0);
    EXPECT_LE(std::abs(out.command[1]), 1.0);
    sim.setCommand({out.command[0], out.command[1]}, 0.04 * t);
    sim.step(0.04 * t);
  }
  EXPECT_EQ(replans, (std::vector<bool>{true, false, false, false, true, false, false, false, true}));

  // The velocity is required, and must be finite.
  const auto obs = sim.observation();
  auto bad = c.tick(obs.data(), obs.size());
  EXPECT_FALSE(bad.active);
  EXPECT_NE(bad.error.find("proprio"), std::string::npos) << bad.error;
  bad = c.tick(obs.data(), obs.size(), {NAN, 0.f});
  EXPECT_FALSE(bad.active);
  EXPECT_NE(bad.error.find("not finite"), std::string::npos) << bad.error;
  // A Two-Rooms-sized observation is refused, naming the maze's shape.
  const std::vector<uint8_t> small(2 * 65 * 65, 1);
  bad = c.tick(small.data(), small.size(), {0.f, 0.f});
  EXPECT_NE(bad.error.find("3x64x64"), std::string::npos) << bad.error;
  EXPECT_FALSE(c.setGoal(std::vector<uint8_t>(3 * 64 * 64, 0), std::nullopt).success);
}

TEST(MazeMpcController, SwapsBetweenTwoRoomsAndMazeCheckpoints)
{
  test::TempDir dir;
  control::MpcController c(mazeSettings());
  ASSERT_TRUE(c.loadCheckpoint(saveTwoRoomsModel(dir.file("tr.pt"))).success);
  EXPECT_EQ(c.env()->name(), "two_rooms");
  EXPECT_EQ(c.env()->commandKind(), plan::CommandKind::kVelocity);
  std::vector<uint8_t> tr_goal(2 * 65 * 65);
  env::renderObservation(env::TwoRoomsGeometry(), {40.0, 20.0}, tr_goal.data());
  ASSERT_TRUE(c.setGoal(tr_goal, std::nullopt).success);

  ASSERT_TRUE(c.loadCheckpoint(saveMazeModel(dir.file("maze.pt"))).success);
  EXPECT_EQ(c.env()->name(), "point_maze");
  EXPECT_EQ(c.mode(), control::MpcMode::kIdle) << "a Two-Rooms goal cannot carry over to the maze";
  // A Two-Rooms tick on the maze model is refused; the maze's is taken.
  EXPECT_FALSE(c.setGoal(tr_goal, std::nullopt).success);
}

TEST(MazeMpcController, BadMazeCheckpointsKeepThePreviousModel)
{
  test::TempDir dir;
  control::MpcController c(mazeSettings());
  ASSERT_TRUE(c.loadCheckpoint(saveMazeModel(dir.file("maze.pt"))).success);
  // A maze checkpoint without its physics section.
  const model::ModelConfig mc = test::tinyMazeModelConfig();
  auto m = model::makeWorldModel(mc);
  train::CheckpointMeta meta;
  meta.env = "point_maze";
  meta.config = {{"model", mc.toJson()}};
  train::saveCheckpoint(dir.file("nophys.pt"), m, nullptr, nullptr, meta);
  auto r = c.loadCheckpoint(dir.file("nophys.pt"));
  EXPECT_FALSE(r.success);
  EXPECT_NE(r.message.find("config.maze"), std::string::npos) << r.message;
  // An unknown environment.
  meta.env = "ant_umaze";
  train::saveCheckpoint(dir.file("ant.pt"), m, nullptr, nullptr, meta);
  r = c.loadCheckpoint(dir.file("ant.pt"));
  EXPECT_FALSE(r.success);
  EXPECT_NE(r.message.find("ant_umaze"), std::string::npos) << r.message;
  EXPECT_EQ(c.env()->name(), "point_maze");
  EXPECT_EQ(c.checkpointPath(), dir.file("maze.pt"));
}

}  // namespace pldm
