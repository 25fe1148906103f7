// The chase: the chaser's shortest-path pursuit through the door, the seeded starts, the config's refusals, and
// the one evaluator scoring avoidance (success = never caught) with the scripted floors.

#include "pldm/envs/two_rooms/chase.h"
#include "pldm/eval/checkpoint_eval.h"
#include "pldm/eval/episode_tracker.h"
#include "pldm/eval/evaluator.h"
#include "pldm/methods/registry.h"
#include "pldm/methods/scripted/scripted.h"
#include "pldm/plan/costs.h"
#include "test_util.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>

namespace pldm
{
namespace
{
using envs::ChaseConfig;
using envs::ChaseTasks;
using envs::Pursuit;
using Vec2 = Eigen::Vector2d;

/// Steps a chaser after a still agent with the evaluation dynamics; returns the steps it took to catch it, or -1.
int stepsToCatch(const Vec2& chaser_start, const Vec2& agent, double speed, int budget)
{
  const env::TwoRoomsGeometry g;
  env::TwoRoomsEnv chaser(g, 1, env::CollisionModel::kSlide, 5);
  env::BatchMatrix s(1, 2);
  s.row(0) = chaser_start.transpose();
  chaser.reset(s);
  Pursuit pursuit(g);
  for (int t = 0; t < budget; ++t)
  {
    if ((chaser.states().row(0).transpose() - agent).norm() < 1.4)
      return t;
    env::BatchMatrix a(1, 2);
    a.row(0) = pursuit.move(chaser.states().row(0).transpose(), agent, speed).transpose();
    chaser.step(a);
  }
  return -1;
}

ConfigNode chaseNode(const std::string& extra)
{
  return ConfigNode::loadString("task: chase\n" + extra, "chase.yaml");
}

std::string configErrorOf(const std::string& yaml)
{
  try
  {
    ChaseConfig::fromConfig(chaseNode(yaml));
  }
  catch (const ConfigError& e)
  {
    return e.what();
  }
  return "";
}

eval::EvalReport runScripted(const std::string& method, const ChaseConfig& c)
{
  const ChaseTasks tasks(env::TwoRoomsGeometry(), c);
  methods::AgentRequest r;
  const auto root = ConfigNode::loadString("random: {max_norm: 1.84}\n", "eval.yaml");
  r.config = &root;
  r.action_dim = 2;
  auto agent = methods::registry().at(method).make_agent(r);
  return eval::evaluate(*agent, tasks, c.protocol());
}
}  // namespace

TEST(Chase, ThePursuerRunsStraightAtAnAgentItSees)
{
  Pursuit p{env::TwoRoomsGeometry()};
  const Vec2 m = p.move({10.0, 30.0}, {20.0, 30.0}, 1.5);
  EXPECT_NEAR(m.x(), 1.5, 1e-12);
  EXPECT_NEAR(m.y(), 0.0, 1e-12);
  // Never past the agent.
  EXPECT_NEAR(p.move({10.0, 30.0}, {10.5, 30.0}, 2.0).norm(), 0.5, 1e-12);
  EXPECT_EQ(p.move({10.0, 30.0}, {10.0, 30.0}, 1.0), Vec2::Zero());
}

TEST(Chase, ThePursuerGoesRoundTheWallThroughTheDoor)
{
  const env::TwoRoomsGeometry g;
  Pursuit p(g);
  // The door is near the top (rows doorBottom..doorTop); from low in the left room the agent, low in the right
  // room, is behind the wall: the first move must climb toward the door, not run into the wall.
  const Vec2 chaser(20.0, 50.0), agent(45.0, 50.0);
  const Vec2 m = p.move(chaser, agent, 1.0);
  EXPECT_NEAR(m.norm(), 1.0, 1e-9);
  EXPECT_LT(m.y(), -0.5) << "the chaser must head up toward the door, moved " << m.transpose();
  EXPECT_TRUE(std::isfinite(p.field(20, 50))) << "the left room reaches the agent through the door";
  EXPECT_FALSE(p.freeCell(g.wall_x, 50));
  EXPECT_TRUE(p.freeCell(g.wall_x, g.door_y));
  // Driven by the dynamics it catches a still agent in the other room, at every speed of the sweep.
  for (double speed : {0.5, 1.0, 2.0})
  {
    const int steps = stepsToCatch(chaser, agent, speed, 400);
    EXPECT_GT(steps, 0) << "speed " << speed;
    // The geodesic is about 2 x 40 px up and down plus the width: at most ~100 px.
    EXPECT_LT(steps, 110.0 / speed + 10) << "speed " << speed;
  }
}

TEST(Chase, StartsAreSeededAndFollowTheConfig)
{
  ChaseConfig c;
  c.episodes = 40;
  const ChaseTasks a(env::TwoRoomsGeometry(), c), b(env::TwoRoomsGeometry(), c);
  int same = 0;
  for (int k = 0; k < a.numTasks(); ++k)
  {
    EXPECT_EQ(a.task(k).start, b.task(k).start);
    EXPECT_EQ(a.task(k).goal, b.task(k).goal);
    const Vec2 agent(a.task(k).start[0], a.task(k).start[1]), chaser(a.task(k).goal[0], a.task(k).goal[1]);
    const env::TwoRoomsGeometry g;
    const bool same_room = env::roomOf(g, agent.x()) == env::roomOf(g, chaser.x());
    EXPECT_EQ(a.task(k).group, same_room ? "same_room" : "opposite_rooms") << k;
    EXPECT_EQ(same_room, k % 2 == 0) << "mixed: even episodes start in one room";
    if (same_room)
    {
      ++same;
      EXPECT_GE((agent - chaser).norm(), c.start_distance_min - 1e-9);
      EXPECT_LE((agent - chaser).norm(), c.start_distance_max + 1e-9);
    }
  }
  EXPECT_EQ(same, 20);
  c.seed = 43;
  EXPECT_NE(ChaseTasks(env::TwoRoomsGeometry(), c).task(0).start, a.task(0).start);
}

TEST(Chase, BadSettingsNameThemselves)
{
  EXPECT_NE(configErrorOf("chaser_speed: -1\n").find("chaser_speed"), std::string::npos);
  EXPECT_NE(configErrorOf("chaser_speed: .nan\n").find("chaser_speed"), std::string::npos);
  EXPECT_NE(configErrorOf("chaser_speed: 1.0e9\n").find("chaser_speed"), std::string::npos);
  EXPECT_NE(configErrorOf("start_distance_min: 1.0\n").find("start_distance_min"), std::string::npos);
  EXPECT_NE(configErrorOf("start_distance_min: 12\nstart_distance_max: 10\n").find("start_distance_max"),
            std::string::npos);
  EXPECT_NE(configErrorOf("starts: nearby\n").find("starts"), std::string::npos);
  EXPECT_EQ(configErrorOf("chaser_speed: 2.0\n"), "");
}

TEST(Chase, TheEvaluatorScoresAvoidanceWithTheFloors)
{
  ChaseConfig c;
  c.episodes = 20;
  c.max_steps = 100;
  c.record_paths = 2;
  // A still agent is caught by a moving chaser, and never by a still one.
  const auto zero = runScripted("zero", c);
  EXPECT_EQ(zero.objective, env::Objective::kAvoid);
  EXPECT_LE(zero.success_rate, 0.1) << "a chaser at 1 px per step catches most still agents in 100 steps";
  for (const auto& r : zero.records)
  {
    EXPECT_EQ(r.success, r.steps_to_failure < 0);
    EXPECT_EQ(r.steps_to_success, -1);
    if (!r.success)
    {
      EXPECT_LT(r.min_distance, c.catch_distance);
    }
  }
  ASSERT_EQ(zero.mean_distance_by_step.size(), static_cast<size_t>(c.max_steps) + 1);
  EXPECT_LT(zero.mean_distance_by_step.back(), zero.mean_distance_by_step.front());
  ASSERT_EQ(zero.records[0].target_path.size(), static_cast<size_t>(c.max_steps) + 1);
  EXPECT_EQ(zero.records[0].target_path.size(), zero.records[0].path.size());
  const auto j = zero.toJson();
  EXPECT_EQ(j.at("objective"), "avoid");
  EXPECT_TRUE(j.at("episode_results")[0].contains("steps_to_failure"));
  EXPECT_FALSE(j.at("episode_results")[0].contains("steps_to_success"));
  EXPECT_TRUE(j.at("episode_results")[0].contains("target_path"));
  EXPECT_TRUE(j.at("groups").contains("same_room"));

  c.chaser_speed = 0.0;
  const auto still = runScripted("zero", c);
  EXPECT_EQ(still.success_rate, 1.0);
  // A random walk beside a still chaser: every episode is scored, none is dropped.
  const auto random = runScripted("random", c);
  EXPECT_EQ(random.episodes, c.episodes);
  EXPECT_GE(random.success_rate, 0.5);
}

// The ROS runner scores a chase from the robot's and the chaser's poses with EpisodeTracker: replayed through it,
// the evaluator's recorded paths give the evaluator's catches, closest approaches and distance curve.
TEST(Chase, TheStepTrackerScoresAChaseAsTheEvaluatorDoes)
{
  ChaseConfig c;
  c.episodes = 12;
  c.max_steps = 60;
  c.chaser_speed = 0.5;  // slow enough that some random walks escape
  c.record_paths = c.episodes;
  const auto report = runScripted("random", c);
  std::vector<std::vector<double>> curves;
  int caught = 0;
  for (const auto& r : report.records)
  {
    eval::EpisodeTracker tracker(r.start, r.goal, c.catch_distance, true, env::Objective::kAvoid);
    ASSERT_EQ(r.path.size(), r.target_path.size());
    for (size_t t = 0; t < r.path.size(); ++t)
    {
      tracker.observe(static_cast<int>(t), {r.path[t][0], r.path[t][1]}, {r.target_path[t][0], r.target_path[t][1]});
      EXPECT_FALSE(tracker.decided()) << "a chase runs to its last step";
    }
    const auto& mine = tracker.record();
    EXPECT_EQ(mine.success, r.success);
    EXPECT_EQ(mine.steps_to_failure, r.steps_to_failure);
    EXPECT_NEAR(mine.min_distance, r.min_distance, 1e-4);
    EXPECT_EQ(mine.target_path.size(), r.target_path.size());
    caught += r.success ? 0 : 1;
    curves.push_back(tracker.distances());
  }
  EXPECT_GT(caught, 0) << "the comparison must see catches";
  EXPECT_LT(caught, c.episodes) << "and escapes";
  const auto curve = eval::meanDistanceByStep(curves);
  ASSERT_EQ(curve.size(), report.mean_distance_by_step.size());
  for (size_t t = 0; t < curve.size(); ++t)
    EXPECT_NEAR(curve[t], report.mean_distance_by_step[t], 1e-4) << "step " << t;
  // Each objective is observed its own way.
  eval::EpisodeTracker reach({0, 0}, {1, 1}, 1.0, false);
  EXPECT_THROW(reach.observe(0, {0, 0}, {1, 1}), std::logic_error);
  eval::EpisodeTracker avoid({0, 0}, {1, 1}, 1.0, false, env::Objective::kAvoid);
  EXPECT_THROW(avoid.observe(0, {0, 0}), std::logic_error);
}

TEST(Chase, ReportsPlotAsThePapersFigureAndAsEpisodes)
{
  // pldm_eval --method zero's reports at two speeds, then the figure and the episodes with the chaser's path.
  test::TempDir dir;
  std::vector<std::string> reports;
  for (const char* speed : {"0.5", "1.0"})
  {
    const auto root = ConfigNode::loadString(std::string("eval: {task: chase, episodes: 4, max_steps: 40, "
                                                         "record_paths: 2, chaser_speed: ") + speed + "}\n",
                                             "chase.yaml");
    const auto j = eval::evaluateScripted("zero", "two_rooms", root, ".", {});
    reports.push_back(dir.file(std::string("zero_") + speed + ".json"));
    std::ofstream(reports.back()) << j.dump();
  }
  const std::string plot = "/usr/bin/python3 " + test::source("scripts/pldm_plot.py");
  auto r = test::run(plot + " chase --series Zero " + reports[0] + " " + reports[1] + " --out " + dir.file("c.png"));
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_GT(std::filesystem::file_size(dir.file("c.png")), 1000u);
  r = test::run(plot + " eval " + reports[1] + " --out " + dir.file("e.png"));
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_GT(std::filesystem::file_size(dir.file("e.png")), 1000u);
  // A goal-reaching report is not a chase report: said, not drawn.
  const auto reach = eval::evaluateScripted(
      "zero", "two_rooms", ConfigNode::loadString("eval: {episodes: 2, max_steps: 5}\n", "reach.yaml"), ".", {});
  std::ofstream(dir.file("reach.json")) << reach.dump();
  r = test::run(plot + " chase --series Zero " + dir.file("reach.json") + " --out " + dir.file("x.png"));
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.output.find("not a chase report"), std::string::npos) << r.output;
}

TEST(Chase, GoalOnlyAgentsRefuseToAvoid)
{
  // The Agent default: a method that reaches goals only says so by name.
  struct GoalOnly : agent::Agent
  {
    std::string method() const override { return "goal_only"; }
    void reset(const std::vector<uint64_t>&) override {}
    void setGoals(const agent::ObservationBatch&) override {}
    env::BatchMatrix act(const agent::ObservationBatch&, int, int) override { return {}; }
    void retain(const std::vector<int64_t>&) override {}
    const agent::ActTiming& lastTiming() const override { return t; }
    nlohmann::json describe() const override { return {}; }
    agent::ActTiming t;
  } a;
  try
  {
    a.setAvoidTargets({});
    FAIL() << "no error";
  }
  catch (const std::invalid_argument& e)
  {
    EXPECT_NE(std::string(e.what()).find("goal_only"), std::string::npos) << e.what();
  }
}

TEST(Chase, HeldReductionsKeepTheSmallestOrTheLastStep)
{
  plan::HeldStepCost min(plan::HorizonReduction::kMin), last(plan::HorizonReduction::kLast);
  for (float v : {3.f, 1.f, 2.f})
  {
    min.add(torch::tensor({v}));
    last.add(torch::tensor({v}));
  }
  EXPECT_FLOAT_EQ(min.result(3).item<float>(), 3.f);
  EXPECT_FLOAT_EQ(last.result(3).item<float>(), 6.f);
  plan::AvoidCostSettings s;
  s.reduction = "last";
  EXPECT_EQ(plan::AvoidCost(s).reduction(), plan::HorizonReduction::kLast);
  EXPECT_EQ(plan::AvoidCost(s).toJson().at("reduction"), "last");
  EXPECT_EQ(plan::AvoidCost().toJson().at("reduction"), "sum");
}

}  // namespace pldm
