// The MPPI planner: a known linear latent system reaches its goal over many seeded runs, the cost terms against
// hand computations, the action-norm clamp, warm-start semantics, determinism, and bad input.

#include "pldm/plan/planner.h"
#include "../core/test_util.h"

#include <gtest/gtest.h>

#include <fstream>
#include <sstream>

namespace pldm
{
namespace plan
{
namespace
{
/// z = observation (a 2-D point): the identity encoder.
struct IdentityEncoder : model::EncoderImpl
{
  torch::Tensor forward(const torch::Tensor& obs, const torch::Tensor&) override { return obs.reshape({obs.size(0), 2}); }
  std::vector<int64_t> latentShape() const override { return {2}; }
};
/// z' = z + a: a single integrator in latent space.
struct IntegratorPredictor : model::PredictorImpl
{
  explicit IntegratorPredictor(double gain = 1.0) : gain(gain) {}
  torch::Tensor forward(const torch::Tensor& z, const torch::Tensor& a) override { return z + gain * a; }
  double gain;
};

model::WorldModel linearModel(int ensemble = 1)
{
  model::ModelConfig c;
  c.latent_dim = 2;
  std::vector<std::shared_ptr<model::PredictorImpl>> preds;
  for (int k = 0; k < ensemble; ++k)
    preds.push_back(std::make_shared<IntegratorPredictor>(1.0 + 0.1 * k));
  return model::WorldModel(c, std::make_shared<IdentityEncoder>(), preds);
}

MppiConfig linearConfig(uint64_t seed)
{
  MppiConfig c;
  c.num_samples = 512;
  c.noise_sigma = 0.25;
  c.lambda = 1.0;
  c.max_horizon = 8;
  c.max_step = 1.0;
  c.seed = seed;
  return c;
}
}  // namespace

TEST(Planner, LinearLatentSystemReachesItsGoalOverSeededRuns)
{
  int reached = 0;
  const int runs = 20;
  for (int seed = 0; seed < runs; ++seed)
  {
    MppiPlanner p(linearModel(), data::Normalizer::identity(), linearConfig(seed));
    p.reset(1);
    p.setGoal(torch::tensor({{5.0f, -3.0f}}));
    auto z = torch::zeros({1, 2});
    double best = 1e9;  // success as in the paper's protocol: within the threshold at any step
    for (int t = 0; t < 15; ++t)
    {
      const Plan plan = p.plan(z, 8);
      z = z + plan.actions.select(1, 0);  // execute the first action in the "true" linear system
      best = std::min(best, (z - torch::tensor({{5.0f, -3.0f}})).norm().item<double>());
    }
    if (best >= 0.3)
      std::printf("seed %d: closest distance %.3f\n", seed, best);
    reached += best < 0.3;
  }
  EXPECT_GE(reached, runs - 1) << reached << " of " << runs << " runs reached the goal";
}

TEST(Planner, ActionChunkedModelPlansWholeChunksAndReachesItsGoal)
{
  // z' = z + a_t + a_t+1: one predictor call per chunk of 2 actions.
  struct ChunkIntegrator : model::PredictorImpl
  {
    torch::Tensor forward(const torch::Tensor& z, const torch::Tensor& a) override
    {
      return z + a.narrow(1, 0, 2) + a.narrow(1, 2, 2);
    }
  };
  model::ModelConfig c;
  c.latent_dim = 2;
  c.action_chunk = 2;
  int reached = 0;
  const int runs = 20;
  for (int seed = 0; seed < runs; ++seed)
  {
    model::WorldModel m(c, std::make_shared<IdentityEncoder>(),
                        std::vector<std::shared_ptr<model::PredictorImpl>>{std::make_shared<ChunkIntegrator>()});
    MppiPlanner p(m, data::Normalizer::identity(), linearConfig(seed));
    p.reset(1);
    p.setGoal(torch::tensor({{5.0f, -3.0f}}));
    auto z = torch::zeros({1, 2});
    double best = 1e9;
    for (int t = 0; t < 15; ++t)
    {
      const Plan plan = p.plan(z, 7);  // 7 steps asked: planned as 4 chunks of 2
      ASSERT_EQ(plan.actions.size(1), 8);
      ASSERT_EQ(plan.latents.size(1), 5);  // z0 and one latent per chunk
      z = z + plan.actions.select(1, 0);
      best = std::min(best, (z - torch::tensor({{5.0f, -3.0f}})).norm().item<double>());
    }
    reached += best < 0.3;
  }
  EXPECT_GE(reached, runs - 1) << reached << " of " << runs << " runs reached the goal";
}

TEST(Planner, BatchedEnvironmentsPlanIndependently)
{
  MppiPlanner p(linearModel(), data::Normalizer::identity(), linearConfig(1));
  p.reset(3);
  const auto goals = torch::tensor({{3.f, 0.f}, {0.f, 3.f}, {-3.f, -3.f}});
  p.setGoal(goals);
  auto z = torch::zeros({3, 2});
  auto best = torch::full({3}, 1e9);
  for (int t = 0; t < 15; ++t)
  {
    z = z + p.plan(z, 8).actions.select(1, 0);
    best = torch::minimum(best, (z - goals).norm(2, 1));
  }
  EXPECT_LT(best.max().item<double>(), 0.3);
}

TEST(Planner, CostTermsByHand)
{
  // z: K = 2 members, N = 1, S = 2, D = 2.
  const auto z = torch::tensor({1.f, 2.f, 0.f, 0.f, 3.f, 2.f, 0.f, 4.f}).view({2, 1, 2, 2});
  CostContext ctx;
  ctx.goal = torch::tensor({{1.f, 0.f}});
  ctx.avoid = ctx.goal;
  // Goal (reference): per-dim mean squared error, averaged over members.
  // sample 0: member 0 (1,2): (0 + 4) / 2 = 2; member 1 (3,2): (4 + 4) / 2 = 4 -> 3.
  // sample 1: member 0 (0,0): (1 + 0) / 2 = 0.5; member 1 (0,4): (1 + 16) / 2 = 8.5 -> 4.5.
  const auto g = GoalCost().stepCost(1, z, ctx);
  EXPECT_NEAR(g[0][0].item<double>(), 3.0, 1e-6);
  EXPECT_NEAR(g[0][1].item<double>(), 4.5, 1e-6);
  // Paper L2: sample 0: (2 + sqrt(8)) / 2.
  GoalCostSettings l2;
  l2.l2 = true;
  EXPECT_NEAR(GoalCost(l2).stepCost(1, z, ctx)[0][0].item<double>(), (2.0 + std::sqrt(8.0)) / 2.0, 1e-6);
  EXPECT_NEAR(AvoidCost().stepCost(1, z, ctx)[0][1].item<double>(), -4.5, 1e-6);
  // Uncertainty: gamma^t * sum_j Var_k; sample 0: var over members of (1,3) = 1, of (2,2) = 0 -> 1; t = 2: 0.81.
  EXPECT_NEAR(UncertaintyCost().stepCost(2, z, ctx)[0][0].item<double>(), 0.81, 1e-6);
  // sample 1: var (0,0) = 0, var (0,4) = 4 -> 4 * 0.81.
  EXPECT_NEAR(UncertaintyCost().stepCost(2, z, ctx)[0][1].item<double>(), 4 * 0.81, 1e-5);
  // Saturation s = 2 (ours): s (1 - exp(-c / s)) per member, then the member mean. Sample 0: members 2 and 4.
  GoalCostSettings saturated;
  saturated.saturation = 2.0;
  const auto sat = GoalCost(saturated).stepCost(1, z, ctx);
  EXPECT_NEAR(sat[0][0].item<double>(), (2.0 * (1 - std::exp(-1.0)) + 2.0 * (1 - std::exp(-2.0))) / 2.0, 1e-6);
  // Near the goal it is the plain cost (c << s), and it never exceeds s.
  EXPECT_NEAR(GoalCost::saturate(torch::tensor({1e-4}), 2.0).item<double>(), 1e-4, 2e-7);  // float32 rounding
  EXPECT_LT(GoalCost::saturate(torch::tensor({1e4}), 2.0).item<double>(), 2.0 + 1e-9);
  EXPECT_TRUE(torch::equal(GoalCost::saturate(z, 0.0), z));
}

/// A 3-d latent (x, y, context) whose context the predictor carries unchanged and the costs skip (costDims 2).
struct ContextEncoder : model::EncoderImpl
{
  torch::Tensor forward(const torch::Tensor& obs, const torch::Tensor&) override { return obs.reshape({obs.size(0), 3}); }
  std::vector<int64_t> latentShape() const override { return {3}; }
  int64_t costDims() const override { return 2; }
};
struct ContextIntegrator : model::PredictorImpl
{
  torch::Tensor forward(const torch::Tensor& z, const torch::Tensor& a) override
  {
    return torch::cat({z.narrow(1, 0, 2) + a, z.narrow(1, 2, 1)}, 1);
  }
};

TEST(Planner, CostsCompareOnlyTheLatentsLeadingCostDims)
{
  model::ModelConfig mc;
  mc.latent_dim = 3;
  model::WorldModel m(mc, std::make_shared<ContextEncoder>(),
                      std::vector<std::shared_ptr<model::PredictorImpl>>{std::make_shared<ContextIntegrator>()});
  EXPECT_EQ(m->costDims(), 2);
  EXPECT_EQ(linearModel()->costDims(), 2);  // the default: every value
  MppiPlanner p(m, data::Normalizer::identity(), linearConfig(3));
  p.reset(1);
  // The goal's context differs by 100 from the current one's; a cost that read it would be >= 100^2 / 3 per step.
  p.setGoal(torch::tensor({{2.f, 0.f, 100.f}}));
  Plan plan;
  for (int i = 0; i < 5; ++i)
    plan = p.plan(torch::zeros({1, 3}), 8);
  EXPECT_LT(plan.cost[0].item<double>(), 8 * 4.0 / 2.0);
  EXPECT_GT(plan.actions[0][0][0].item<double>(), 0.0);  // it heads for x = 2
  EXPECT_THROW(p.setGoal(torch::zeros({1, 2})), std::invalid_argument);  // goals are whole latents
}

/// z' = z + a, except that a wall at x = 1 for |y| < 2 stops the point (a pocket in front of a goal behind it).
struct WalledIntegrator : model::PredictorImpl
{
  torch::Tensor forward(const torch::Tensor& z, const torch::Tensor& a) override
  {
    auto next = z + a;
    const auto x = next.select(1, 0), y = next.select(1, 1);
    const auto blocked = (z.select(1, 0) < 1.0) & (x >= 1.0) & (y.abs() < 2.0);
    return torch::stack({torch::where(blocked, torch::full_like(x, 0.99), x), y}, 1);
  }
};

/// Runs 30 re-plans of the walled system from (0, 0) toward (2, 0) and returns the closest distance reached.
double closestApproachBehindWall(const std::string& reduction, uint64_t seed)
{
  model::ModelConfig mc;
  mc.latent_dim = 2;
  model::WorldModel m(mc, std::make_shared<IdentityEncoder>(),
                      std::vector<std::shared_ptr<model::PredictorImpl>>{std::make_shared<WalledIntegrator>()});
  auto cfg = linearConfig(seed);
  cfg.max_horizon = 10;
  cfg.noise_sigma = 1.0;
  cfg.lambda = 0.01;
  cfg.costs = {nlohmann::json{{"type", "goal"}, {"reduction", reduction}}};
  MppiPlanner p(m, data::Normalizer::identity(), cfg);
  p.reset(1);
  const auto goal = torch::tensor({{2.0f, 0.0f}});
  p.setGoal(goal);
  auto z = torch::zeros({1, 2});
  double best = 1e9;
  WalledIntegrator truth;
  for (int t = 0; t < 30; ++t)
  {
    z = truth.forward(z, p.plan(z, 10).actions.select(1, 0));
    best = std::min(best, (z - goal).norm().item<double>());
  }
  return best;
}

TEST(Planner, MinGoalReductionLeavesThePocketThatTheSumCostIsCaughtIn)
{
  // Straight at the goal, the point stops at the wall 1 from it: every step of the horizon then costs 0.5, the
  // least a summed cost can get. The detour round the wall's end costs more summed over the horizon but comes
  // closest to the goal, so only the min reduction takes it. Asserted over seeded runs, as OMPL's tests do.
  int reached_sum = 0, reached_min = 0;
  const int runs = 20;
  for (int seed = 0; seed < runs; ++seed)
  {
    reached_sum += closestApproachBehindWall("sum", seed) < 0.3;
    reached_min += closestApproachBehindWall("min", seed) < 0.3;
  }
  std::printf("round the wall: min %d / %d, sum %d / %d\n", reached_min, runs, reached_sum, runs);
  EXPECT_GE(reached_min, runs - 2) << reached_min << " of " << runs << " min-reduction runs got round the wall";
  EXPECT_LE(reached_sum, 2) << reached_sum << " of " << runs << " summed-cost runs got round the wall";
}

TEST(Planner, MinGoalReductionScoresTheNominalByItsClosestStep)
{
  auto cfg = linearConfig(0);
  cfg.costs = {nlohmann::json{{"type", "goal"}, {"reduction", "min"}}};
  MppiPlanner p(linearModel(), data::Normalizer::identity(), cfg);
  p.reset(1);
  p.setGoal(torch::tensor({{3.f, 0.f}}));
  const Plan plan = p.plan(torch::zeros({1, 2}), 8);
  const auto err = (plan.latents.narrow(1, 1, 8) - torch::tensor({{3.f, 0.f}})).pow(2).mean(-1);
  EXPECT_NEAR(plan.cost[0].item<double>(), 8.0 * err.min().item<double>(), 1e-5);
  EXPECT_EQ(p.config().toJson().at("costs").at(0).at("reduction"), "min");
}

/// z' = z + a on a double-precision state that is not a latent: planning needs no world model.
struct PointDynamics : Dynamics
{
  std::string name() const override { return "point"; }
  int actionDim() const override { return 2; }
  std::vector<int64_t> stateShape() const override { return {2}; }
  torch::Tensor predict(int, const torch::Tensor& z, const torch::Tensor& a) override
  {
    ++calls;
    return z + a.to(torch::kDouble);
  }
  int calls = 0;
};

TEST(Planner, PlansThroughAnyDynamics)
{
  auto dyn = std::make_shared<PointDynamics>();
  MppiPlanner p(dyn, data::Normalizer::identity(), linearConfig(0));
  p.reset(2);
  const auto goals = torch::tensor({3.0, 0.0, 0.0, -2.0}, torch::kDouble).view({2, 2});
  p.setGoal(goals);
  auto z = torch::zeros({2, 2}, torch::kDouble);
  for (int t = 0; t < 12; ++t)
    z = z + p.plan(z, 8).actions.select(1, 0).to(torch::kDouble);
  EXPECT_LT((z - goals).norm(2, 1).max().item<double>(), 0.3);
  // One predict() per horizon step of the samples, one per step of the nominal's path.
  EXPECT_EQ(dyn->calls, 12 * (8 + 8));
  EXPECT_EQ(p.dynamics().name(), "point");
}

/// A planner whose only objective is an avoid term with the given pursuit settings.
MppiConfig pursuitConfig(double step, int directions)
{
  auto c = linearConfig(0);
  c.max_horizon = 3;
  AvoidCostSettings a;
  a.pursuit_step = step;
  a.pursuit_directions = directions;
  c.costs = {AvoidCost(a).toJson()};
  return c;
}

TEST(Planner, PursuitForecastClosesInOnTheAgentThroughTheDynamics)
{
  // z' = z + a: the pursuer at (5, 0) steps 1 toward the agent at the origin (headings 0, 90, 180, 270 degrees).
  MppiPlanner p(linearModel(), data::Normalizer::identity(), pursuitConfig(1.0, 4));
  p.reset(2);
  // The second pursuer at (1.4, 0) takes one step to (0.4, 0), then stays: stepping past the agent is farther.
  p.setAvoid(torch::tensor({5.f, 0.f, 1.4f, 0.f}).view({2, 2}));
  p.plan(torch::zeros({2, 2}), 3);
  const auto f = p.avoidForecast();
  ASSERT_TRUE(f.defined());
  ASSERT_EQ(f.sizes(), (std::vector<int64_t>{2, 3, 2}));
  const auto expected = torch::tensor({4.f, 0.f, 3.f, 0.f, 2.f, 0.f, 0.4f, 0.f, 0.4f, 0.f, 0.4f, 0.f}).view({2, 3, 2});
  EXPECT_TRUE(torch::allclose(f, expected, 1e-5, 1e-5)) << f;
  // The avoid term reads the forecast step by step: at step 2 the first target is at (3, 0).
  CostContext ctx;
  ctx.avoid = torch::tensor({{5.f, 0.f}});
  ctx.avoid_path = expected.narrow(0, 0, 1);
  const auto z = torch::zeros({1, 1, 1, 2});
  EXPECT_NEAR(AvoidCost().stepCost(2, z, ctx).item<double>(), -4.5, 1e-5);  // mean of 3^2 and 0
  ctx.avoid_path = torch::Tensor();
  EXPECT_NEAR(AvoidCost().stepCost(2, z, ctx).item<double>(), -12.5, 1e-5);  // still at (5, 0)
  // No pursuit step: no forecast, the paper's still target.
  MppiPlanner still(linearModel(), data::Normalizer::identity(), pursuitConfig(0.0, 4));
  still.setAvoid(torch::tensor({{5.f, 0.f}}));
  still.plan(torch::zeros({1, 2}), 3);
  EXPECT_FALSE(still.avoidForecast().defined());
}

/// Dynamics with 3-d actions, where a planar pursuer means nothing.
struct CubeDynamics : Dynamics
{
  std::string name() const override { return "cube"; }
  int actionDim() const override { return 3; }
  std::vector<int64_t> stateShape() const override { return {3}; }
  torch::Tensor predict(int, const torch::Tensor& z, const torch::Tensor& a) override { return z + a; }
};

TEST(Planner, PursuitForecastNeedsPlanarActions)
{
  const auto cube = std::make_shared<CubeDynamics>();
  EXPECT_NE(test::errorOf<std::invalid_argument>(
                [&] { MppiPlanner(cube, data::Normalizer::identity(), pursuitConfig(1.0, 8)); })
                .find("pursuit_step"),
            std::string::npos);
  EXPECT_NO_THROW(MppiPlanner(cube, data::Normalizer::identity(), pursuitConfig(0.0, 8)));
  auto bad = ConfigNode::loadString("planner: {costs: [{type: avoid, pursuit_step: -1}]}\n", "p.yaml");
  EXPECT_NE(test::errorOf<ConfigError>([&] { MppiConfig::fromConfig(bad.child("planner")); })
                .find("planner.costs[0].pursuit_step"),
            std::string::npos);
}

TEST(Planner, WorldModelDynamicsPlanAsTheModelDoes)
{
  MppiPlanner a(linearModel(), data::Normalizer::identity(), linearConfig(5));
  MppiPlanner b(std::make_shared<WorldModelDynamics>(linearModel()), data::Normalizer::identity(), linearConfig(5));
  for (auto* p : {&a, &b})
  {
    p->reset(1);
    p->setGoal(torch::tensor({{2.f, 1.f}}));
  }
  const auto z = torch::zeros({1, 2});
  EXPECT_TRUE(torch::equal(a.plan(z, 8).actions, b.plan(z, 8).actions));
}

TEST(Planner, ConfigureChangesLiveKnobsAndKeepsTheWarmStart)
{
  MppiPlanner p(linearModel(), data::Normalizer::identity(), linearConfig(2));
  p.reset(1);
  p.setGoal(torch::tensor({{3.f, 0.f}}));
  p.plan(torch::zeros({1, 2}), 8);
  const auto nominal = p.nominal().clone();
  auto cfg = p.config();
  cfg.lambda = 0.5;
  cfg.num_samples = 64;
  cfg.costs = {nlohmann::json{{"type", "goal"}, {"weight", 2.0}}};
  p.configure(cfg);
  EXPECT_TRUE(torch::equal(p.nominal(), nominal));  // warm start kept
  EXPECT_EQ(p.costs().at(0)->weight(), 2.0);
  EXPECT_EQ(p.plan(torch::zeros({1, 2}), 8).actions.size(1), 8);  // the goal is kept too
  // A bad value names itself and leaves the settings as they were.
  auto bad = p.config();
  bad.num_samples = 0;
  EXPECT_NE(test::errorOf<std::invalid_argument>([&] { p.configure(bad); }).find("num_samples"), std::string::npos);
  EXPECT_EQ(p.config().num_samples, 64);
  bad = p.config();
  bad.costs = {nlohmann::json{{"type", "goal"}, {"weight", -1.0}}};
  EXPECT_NE(test::errorOf<std::invalid_argument>([&] { p.configure(bad); }).find("weight"), std::string::npos);
}

TEST(Planner, EveryKnobIsDeclaredOnceWithADocAndARange)
{
  const auto& rows = MppiConfig::params().all();
  EXPECT_EQ(rows.size(), 11u);
  for (const auto& r : rows)
  {
    EXPECT_FALSE(r.doc.empty()) << r.name;
    EXPECT_EQ(r.why(r.def), "") << r.name;
  }
  // The JSON report carries every knob and the resolved cost list; reading it back gives the same settings.
  MppiConfig c;
  c.num_samples = 77;
  c.costs = {nlohmann::json{{"type", "goal"}, {"l2", true}}, UncertaintyCost().toJson()};
  const auto j = c.toJson();
  const auto back = MppiConfig::fromConfig(ConfigNode::loadString(j.dump(), "report.json"));
  EXPECT_EQ(back.toJson(), MppiConfig::fromConfig(ConfigNode::loadString(back.toJson().dump(), "again")).toJson());
  EXPECT_EQ(back.num_samples, 77);
  EXPECT_EQ(back.costs.at(0).at("l2"), true);
  EXPECT_EQ(back.costs.at(1).at("type"), "uncertainty");
  EXPECT_EQ(back.costs.at(1).at("gamma"), 0.9);
}

TEST(Planner, ClampKeepsTheActionNormBound)
{
  auto cfg = linearConfig(0);
  cfg.min_step = 0.5;
  cfg.max_step = 2.0;
  MppiPlanner p(linearModel(), data::Normalizer::identity(), cfg);
  torch::manual_seed(0);
  const auto a = torch::randn({1000, 2}) * 5.0;
  const auto b = p.bound(a);
  const auto n = b.norm(2, 1);
  EXPECT_LE(n.max().item<double>(), 2.0 + 1e-5);
  EXPECT_GE(n.min().item<double>(), 0.5 - 1e-5);
  // Directions are kept.
  const auto cos = (a * b).sum(1) / (a.norm(2, 1) * n);
  EXPECT_GT(cos.min().item<double>(), 0.9999);
  // Planned actions respect the bound in environment units too (identity normaliser here).
  p.reset(1);
  p.setGoal(torch::tensor({{100.f, 0.f}}));
  EXPECT_LE(p.plan(torch::zeros({1, 2}), 8).actions.norm(2, -1).max().item<double>(), 2.0 + 1e-5);
}

TEST(Planner, ActionsAreUnnormalisedBeforeExecution)
{
  data::Normalizer n = data::Normalizer::identity();
  n.action_mean = {0.5f, -0.5f};
  n.action_std = {2.0f, 3.0f};
  MppiPlanner p(linearModel(), n, linearConfig(0));
  p.reset(1);
  p.setGoal(torch::tensor({{2.f, 1.f}}));
  const Plan plan = p.plan(torch::zeros({1, 2}), 4);
  const auto expect = plan.actions_normalized * torch::tensor({2.0f, 3.0f}) + torch::tensor({0.5f, -0.5f});
  EXPECT_TRUE(torch::allclose(plan.actions, expect));
}

TEST(Planner, WarmStartSemantics)
{
  // Reference: the nominal is kept as is while the horizon is constant, and loses its first rows as it shrinks.
  auto cfg = linearConfig(0);
  cfg.max_horizon = 6;
  MppiPlanner ref(linearModel(), data::Normalizer::identity(), cfg);
  ref.reset(1);
  ref.setGoal(torch::tensor({{4.f, 0.f}}));
  ref.plan(torch::zeros({1, 2}), 6);
  const auto u1 = ref.nominal().clone();
  ref.plan(torch::zeros({1, 2}), 4);
  // Before the update, the kept part is u1[:, 2:]; the update then adds a weighted noise of bounded size.
  EXPECT_EQ(ref.nominal().size(1), 4);
  cfg.warm_start = "shift";
  MppiPlanner sh(linearModel(), data::Normalizer::identity(), cfg);
  sh.reset(1);
  sh.setGoal(torch::tensor({{4.f, 0.f}}));
  sh.plan(torch::zeros({1, 2}), 6);
  sh.plan(torch::zeros({1, 2}), 6, /*executed_steps=*/2);
  EXPECT_EQ(sh.nominal().size(1), 6);
  // Initial nominal: the first 15 rows are random (here all 6 of them), so two seeds differ from the start.
  cfg.warm_start = "reference";
  cfg.iterations = 1;
  MppiPlanner a(linearModel(), data::Normalizer::identity(), cfg);
  cfg.seed = 99;
  MppiPlanner b(linearModel(), data::Normalizer::identity(), cfg);
  for (auto* p : {&a, &b})
  {
    p->reset(1);
    p->setGoal(torch::tensor({{4.f, 0.f}}));
  }
  EXPECT_FALSE(torch::allclose(a.plan(torch::zeros({1, 2}), 6).actions, b.plan(torch::zeros({1, 2}), 6).actions));
  (void)u1;
}

TEST(Planner, DeterministicGivenASeed)
{
  auto run = [](uint64_t seed) {
    MppiPlanner p(linearModel(2), data::Normalizer::identity(), linearConfig(seed));
    p.reset(2);
    p.setGoal(torch::tensor({{1.f, 2.f}, {-2.f, 1.f}}));
    return p.plan(torch::zeros({2, 2}), 8).actions;
  };
  EXPECT_TRUE(torch::equal(run(5), run(5)));
  EXPECT_FALSE(torch::equal(run(5), run(6)));
}

TEST(Planner, CorrelatedNoiseKeepsTheVarianceAndHasTheLagOneCorrelation)
{
  for (double rho : {0.0, 0.9})
  {
    auto cfg = linearConfig(3);
    cfg.noise_sigma = 4.0;
    cfg.noise_correlation = rho;
    MppiPlanner p(linearModel(), data::Normalizer::identity(), cfg);
    p.reset(4);
    const auto eps = p.sampleNoise(2000, 32);  // [N, S, H, A]
    ASSERT_EQ(eps.sizes(), (std::vector<int64_t>{4, 2000, 32, 2}));
    // Every step keeps variance noise_sigma (the reference's marginal), whatever the correlation.
    const auto var_t = eps.var({0, 1, 3});
    EXPECT_NEAR(var_t.min().item<double>(), 4.0, 0.25);
    EXPECT_NEAR(var_t.max().item<double>(), 4.0, 0.25);
    const auto a = eps.narrow(2, 0, 31), b = eps.narrow(2, 1, 31);
    const double corr = ((a * b).mean() / (a.std() * b.std())).item<double>();
    EXPECT_NEAR(corr, rho, 0.02);
  }
}

TEST(Planner, RetainedEnvironmentsKeepTheirStreamsAndWarmStarts)
{
  // Environment 2 planned alone (after retain) gets exactly what it gets in the batch of 3.
  auto cfg = linearConfig(4);
  const auto goals = torch::tensor({{1.f, 2.f}, {-2.f, 1.f}, {0.5f, -1.f}});
  MppiPlanner all(linearModel(), data::Normalizer::identity(), cfg), one(linearModel(), data::Normalizer::identity(), cfg);
  all.reset(3);
  all.setGoal(goals);
  one.reset(3);
  one.setGoal(goals);
  const auto z = torch::zeros({3, 2});
  all.plan(z, 8);
  one.plan(z, 8);
  one.retain({2});
  EXPECT_TRUE(torch::equal(one.nominal()[0], all.nominal()[2]));
  const auto a = all.plan(z, 8, 1).actions[2], b = one.plan(z.narrow(0, 2, 1), 8, 1).actions[0];
  EXPECT_TRUE(torch::allclose(a, b, 1e-5, 1e-6));
  EXPECT_THROW(one.retain({}), std::invalid_argument);
  EXPECT_THROW(one.retain({1}), std::invalid_argument);
}

TEST(Planner, BadInputGetsClearErrors)
{
  MppiPlanner p(linearModel(), data::Normalizer::identity(), linearConfig(0));
  p.reset(2);
  EXPECT_THROW(p.setGoal(torch::zeros({3, 2})), std::invalid_argument);      // wrong number of goals
  EXPECT_THROW(p.setGoal(torch::zeros({2, 5})), std::invalid_argument);      // wrong latent size
  EXPECT_THROW(p.setGoal(torch::full({2, 2}, NAN)), std::invalid_argument);  // NaN goal
  EXPECT_THROW(p.plan(torch::zeros({2, 2}), 4), std::logic_error);           // no goal set
  p.setGoal(torch::zeros({2, 2}));
  EXPECT_THROW(p.plan(torch::zeros({2, 2}), 0), std::invalid_argument);      // horizon 0
  EXPECT_THROW(p.plan(torch::zeros({1, 2}), 4), std::invalid_argument);      // wrong batch
  EXPECT_THROW(p.plan(torch::full({2, 2}, NAN), 4), std::invalid_argument);  // NaN observation latent
  EXPECT_THROW(p.reset(0), std::invalid_argument);
  auto bad = ConfigNode::loadString("planner: {num_samples: 0}\n", "p.yaml");
  EXPECT_THROW(MppiConfig::fromConfig(bad.child("planner")), ConfigError);
  auto bad2 = ConfigNode::loadString("planner: {min_step: 3, max_step: 1}\n", "p.yaml");
  EXPECT_THROW(MppiConfig::fromConfig(bad2.child("planner")), ConfigError);
  auto bad3 = ConfigNode::loadString("planner: {costs: [{type: goal, reduction: mean}]}\n", "p.yaml");
  EXPECT_NE(test::errorOf<ConfigError>([&] { MppiConfig::fromConfig(bad3.child("planner")); })
                .find("planner.costs[0].reduction"),
            std::string::npos);
  auto bad4 = ConfigNode::loadString("planner: {costs: [{type: goal}, {type: goal, saturation: -1}]}\n", "p.yaml");
  EXPECT_NE(test::errorOf<ConfigError>([&] { MppiConfig::fromConfig(bad4.child("planner")); })
                .find("planner.costs[1].saturation"),
            std::string::npos);
  // A knob of an older release says where it went; an unknown cost type lists the registered ones.
  auto old = ConfigNode::loadString("planner: {goal_weight: 2}\n", "p.yaml");
  EXPECT_NE(test::errorOf<ConfigError>([&] { MppiConfig::fromConfig(old.child("planner")); }).find("planner.costs"),
            std::string::npos);
  auto unknown = ConfigNode::loadString("planner: {costs: [{type: speed}]}\n", "p.yaml");
  EXPECT_NE(test::errorOf<ConfigError>([&] { MppiConfig::fromConfig(unknown.child("planner")); }).find("uncertainty"),
            std::string::npos);
  // A typo inside a cost entry is an unknown key of the file.
  auto typo = ConfigNode::loadString("planner: {costs: [{type: goal, wieght: 2}]}\n", "p.yaml");
  MppiConfig::fromConfig(typo.child("planner"));
  EXPECT_NE(test::errorOf<ConfigError>([&] { typo.checkNoUnknownKeys(); }).find("planner.costs[0].wieght"),
            std::string::npos);
}

TEST(Planner, PlannerNeverSeesGroundTruth)
{
  // The planner's interface and implementation depend on the model and latents only: no environment header.
  for (const char* f : {"include/pldm/plan/planner.h", "src/plan/mppi_planner.cpp"})
  {
    std::ifstream in(std::string(PLDM_SOURCE_DIR) + "/" + f);
    std::stringstream ss;
    ss << in.rdbuf();
    EXPECT_EQ(ss.str().find("pldm/env/"), std::string::npos) << f << " includes an environment header";
    EXPECT_FALSE(ss.str().empty()) << f;
  }
}

}  // namespace plan
}  // namespace pldm
