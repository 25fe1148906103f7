// The maze oracle (true-simulator MPPI): the geodesic field against hand-computed shortest paths, and the oracle
// planner reaching a goal on an open layout and getting round a wall with the geodesic cost.

#include "pldm/envs/point_maze/oracle.h"
#include "test_util.h"

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <cmath>
#include <fstream>

namespace pldm
{
namespace
{
using eval::GeodesicField;

// Interior row 1 is wall except its last column: from cell (1, 1) to cell (3, 1) the way leads round (2, 4).
const char* kWallLayout = "OOOO/###O/OOOO/OOOO";

TEST(MazeOracle, GeodesicFieldIsEuclideanInTheOpen)
{
  const auto layout = env::MazeLayout::parse("OOOO/OOOO/OOOO/OOOO");
  const Eigen::Vector2d goal = env::cellCentre({4, 4});
  const GeodesicField f(layout, goal, 0.1, 0.05);
  for (const auto& c : {env::Cell{1, 1}, env::Cell{1, 4}, env::Cell{3, 2}, env::Cell{4, 4}})
  {
    const Eigen::Vector2d q = env::cellCentre(c);
    // 8-neighbour grid paths are at most ~8 % longer than the straight line; 0.1 covers the snapping.
    EXPECT_NEAR(f(q.x(), q.y()), (q - goal).norm(), 0.08 * (q - goal).norm() + 0.1) << c.i << "," << c.j;
  }
}

TEST(MazeOracle, GeodesicFieldGoesRoundTheWall)
{
  const auto layout = env::MazeLayout::parse(kWallLayout);
  const Eigen::Vector2d start = env::cellCentre({1, 1}), goal = env::cellCentre({3, 1});
  const GeodesicField f(layout, goal, 0.1, 0.05);
  // By hand: (0.8, 0.8) -> the wall's inner corner inflated by the radius (1.2, 3.4) -> (2.4, 3.4) -> (2.8, 0.8):
  // 2 x sqrt(0.4^2 + 2.6^2) + 1.2 = 6.46, against a straight line of 2.0.
  EXPECT_NEAR((start - goal).norm(), 2.0, 1e-9);
  EXPECT_NEAR(f(start.x(), start.y()), 6.46, 0.35);
  EXPECT_LT(f(goal.x(), goal.y()), 0.05);
  // A centre a hair inside the inflated wall (a contact) reads its nearest free node's distance plus the way
  // there; one deep inside a wall cell still reads a finite value.
  EXPECT_NEAR(f(1.25, 1.8), f(1.2, 1.8), 0.1);
  EXPECT_TRUE(std::isfinite(f(1.8, 1.8)));
  EXPECT_EQ(test::errorOf<std::invalid_argument>([&] { GeodesicField(layout, goal, 0.1, 0.0); }).empty(), false);
  EXPECT_NE(test::errorOf<std::invalid_argument>([&] { GeodesicField(layout, Eigen::Vector2d(1.8, 1.8), 0.1); })
                .find("not in the free space"),
            std::string::npos);
}

eval::MazeEvalConfig shortEval(int max_steps)
{
  eval::MazeEvalConfig e;
  e.max_steps = max_steps;
  e.replan_every = 4;
  return e;
}

plan::MppiConfig smallPlanner(uint64_t seed)
{
  plan::MppiConfig p;
  p.num_samples = 100;
  p.noise_sigma = 5.0;
  p.lambda = 0.0025;
  p.max_horizon = 40;
  p.max_step = 1.0;
  p.seed = seed;
  return p;
}

env::MazeTrial trial(const std::string& layout, env::Cell from, env::Cell to)
{
  env::MazeTrial t;
  t.layout = env::MazeLayout::parse(layout).key();
  t.start = env::cellCentre(from);
  t.goal = env::cellCentre(to);
  t.group = "test";
  return t;
}

TEST(MazeOracle, ReachesAGoalInTheOpen)
{
  const auto t = trial("OOOO/OOOO/OOOO/OOOO", {1, 1}, {4, 4});
  eval::MazeOracleConfig oc;
  const auto r = eval::evaluateMazeOracle({t, t}, shortEval(80), smallPlanner(0), oc, {}, 2);
  ASSERT_EQ(r.episodes, 2);
  EXPECT_EQ(r.successes, 2);
  // Both trials use stream = their index, so they differ, but each reaches the goal in well under 80 steps
  // (4.2 units at <= 0.2 per step is >= 21 steps).
  for (const auto& rec : r.records)
  {
    EXPECT_GE(rec.steps_to_success, 15);
    EXPECT_LT(rec.steps_to_success, 60);
    // The path ends once the evaluator drops the decided trial, at the next re-plan (every 4 steps).
    EXPECT_GE(rec.path.size(), static_cast<size_t>(rec.steps_to_success + 1));
    EXPECT_LE(rec.path.size(), static_cast<size_t>(rec.steps_to_success + 1 + 4));
  }
}

TEST(MazeOracle, SimulatorDynamicsStepLikeTheSimulator)
{
  // The oracle's model is exact: rolled through MppiPlanner's seam, it reproduces the environment's own steps.
  const auto t = trial(kWallLayout, {1, 1}, {3, 1});
  const env::PointMazePhysics physics;
  eval::MazeSimulatorDynamics dyn(physics, {}, 1);
  dyn.setTrials({t});
  env::PointMazeEnv truth({env::MazeLayout::parse(t.layout)}, 1, 0, physics);
  env::BatchMatrix start(1, 4);
  start << t.start.x(), t.start.y(), 0.0, 0.0;
  truth.reset(start);
  torch::Tensor z = dyn.encode(start.data(), 1);
  EXPECT_NEAR(z[0][0].item<double>(), (t.start - t.goal).norm(), 1e-12);
  for (int s = 0; s < 20; ++s)
  {
    const double ax = s < 10 ? 1.0 : -0.25, ay = 0.5;  // exact in float, as the planner's actions are
    env::BatchMatrix a(1, 2);
    a << ax, ay;
    truth.step(a);
    z = dyn.predict(0, z, torch::tensor({{static_cast<float>(ax), static_cast<float>(ay)}}));
    for (int k = 0; k < 4; ++k)
      EXPECT_DOUBLE_EQ(z[0][k + 1].item<double>(), truth.states()(0, k)) << "step " << s << " value " << k;
  }
  // Out-of-range actions are clipped as d4rl clips them; a batch must hold whole trials.
  EXPECT_NO_THROW(dyn.predict(0, z, torch::tensor({{5.f, -5.f}})));
  dyn.setTrials({t, t});
  EXPECT_THROW(dyn.predict(0, torch::zeros({3, 5}, torch::kDouble), torch::zeros({3, 2})), std::invalid_argument);
}

TEST(MazeOracle, BadSettingsAreRejected)
{
  const auto t = trial("OOOO/OOOO/OOOO/OOOO", {1, 1}, {4, 4});
  EXPECT_NE(test::errorOf<std::invalid_argument>([&] {
              eval::evaluateMazeOracle({t}, shortEval(8), smallPlanner(0), {}, {}, 0);
            }).find("threads"),
            std::string::npos);
  const auto node = ConfigNode::loadString("cost: manhattan\n", "oracle.yaml");
  EXPECT_NE(test::errorOf<ConfigError>([&] { eval::MazeOracleConfig::fromConfig(node); }).find("cost"),
            std::string::npos);
}

TEST(MazeOracle, PldmEvalRunsThePlannerThroughTheSimulator)
{
  test::TempDir dir;
  const std::string base = test::bin("pldm_eval") + " --planner-model simulator --config " +
                           test::source("config/point_maze/eval/mpc_heldout.yaml") + " --output " + dir.file("r.json");
  auto r = test::run(base + " --env point_maze --max-trials 2 --samples 50 --threads 2");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto report = nlohmann::json::parse(std::ifstream(dir.file("r.json")));
  EXPECT_EQ(report.at("method"), "simulator_mppi");
  EXPECT_EQ(report.at("episodes"), 2);
  EXPECT_EQ(report.at("threads"), 2);
  const auto& run = report.at("runs").at(0);
  EXPECT_EQ(run.at("oracle").at("cost"), "squared");
  EXPECT_EQ(run.at("agent").at("planner").at("num_samples"), 50);
  EXPECT_EQ(run.at("episode_results").size(), 2u);
  EXPECT_FALSE(run.contains("checkpoint"));
  EXPECT_TRUE(run.contains("trials_hash"));

  // Misuse names itself: no --env, a checkpoint beside it, an environment without a simulator planner.
  r = test::run(base);
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.output.find("needs --env and no --checkpoint"), std::string::npos) << r.output;
  r = test::run(test::bin("pldm_eval") + " --planner-model simulator --env two_rooms --output " + dir.file("t.json"));
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.output.find("env `two_rooms` has no simulator planner"), std::string::npos) << r.output;
  r = test::run(test::bin("pldm_eval") + " --output " + dir.file("t.json"));
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.output.find("--checkpoint"), std::string::npos) << r.output;
}

}  // namespace
}  // namespace pldm
