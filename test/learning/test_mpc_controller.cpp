// MpcController, the logic behind pldm_controller: checkpoint loading with a kept model on failure, target
// validation, ticks, re-plan interval, settings (applied live, keeping the warm start), and checkpoint swaps while
// another thread keeps ticking.

#include "pldm/envs/two_rooms/env.h"
#include "pldm/control/mpc_controller.h"

#include "pldm/plan/planner.h"
#include "pldm/train/checkpoint.h"
#include "../core/test_util.h"
#include "model_test_util.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <atomic>
#include <fstream>
#include <thread>

namespace pldm
{
namespace control
{
using namespace ::pldm::plan;
namespace
{
/// An untrained small model saved as a checkpoint (what is tested here is the plumbing, not planning quality).
/// `recommended`: the planner the checkpoint recommends (as a training config's eval_config records it); null: none.
std::string saveRandomModel(const std::string& path, int latent = 16, const nlohmann::json& recommended = nullptr)
{
  const model::ModelConfig mc = test::tinyTwoRoomsModelConfig(latent, /*hidden=*/32);
  torch::manual_seed(0);
  auto m = model::makeWorldModel(mc);
  train::CheckpointMeta meta;
  meta.config = {{"name", "random"}, {"model", mc.toJson()}, {"geometry", env::TwoRoomsGeometry().toJson()}};
  if (!recommended.is_null())
    meta.config["recommended"] = {{"planner", recommended}};
  meta.normalizer.state_std = {10.f, 10.f};
  train::saveCheckpoint(path, m, nullptr, nullptr, meta);
  return path;
}

std::vector<uint8_t> observationAt(double x, double y)
{
  std::vector<uint8_t> obs(2 * 65 * 65);
  env::renderObservation(env::TwoRoomsGeometry(), {x, y}, obs.data());
  return obs;
}

MpcSettings smallSettings()
{
  MpcSettings s;
  s.planner.num_samples = 32;
  s.horizon = 8;
  return s;
}

double maxAbsDiff(const std::vector<double>& a, const std::vector<double>& b)
{
  EXPECT_EQ(a.size(), b.size());
  double d = 0.0;
  for (size_t i = 0; i < std::min(a.size(), b.size()); ++i)
    d = std::max(d, std::abs(a[i] - b[i]));
  return d;
}
}  // namespace

TEST(MpcController, LoadFailuresKeepThePreviousModel)
{
  test::TempDir dir;
  MpcController c(smallSettings());
  auto r = c.loadCheckpoint(dir.file("missing.pt"));
  EXPECT_FALSE(r.success);
  EXPECT_NE(r.message.find("no such checkpoint"), std::string::npos) << r.message;
  EXPECT_FALSE(c.loaded());
  EXPECT_FALSE(c.loadCheckpoint("").success);

  const std::string good = saveRandomModel(dir.file("good.pt"));
  std::string summary;
  r = c.loadCheckpoint(good, &summary);
  ASSERT_TRUE(r.success) << r.message;
  const auto j = nlohmann::json::parse(summary);
  EXPECT_EQ(j.at("model").at("encoder"), "fast_cnn");
  EXPECT_EQ(j.at("probe"), false);
  EXPECT_EQ(c.observationSize(), 2 * 65 * 65);

  std::ofstream(dir.file("garbage.pt")) << "not a checkpoint";
  r = c.loadCheckpoint(dir.file("garbage.pt"));
  EXPECT_FALSE(r.success);
  EXPECT_NE(r.message.find("previous model stays"), std::string::npos) << r.message;
  EXPECT_EQ(r.message.find(dir.file("garbage.pt"), 1), std::string::npos) << "the path is named once: " << r.message;
  r = c.loadCheckpoint(dir.file("."));
  EXPECT_NE(r.message.find("a directory, not a checkpoint file"), std::string::npos) << r.message;
  EXPECT_EQ(c.checkpointPath(), good);
}

TEST(MpcController, ValidatesTargetsAndObservations)
{
  test::TempDir dir;
  MpcController c(smallSettings());
  EXPECT_FALSE(c.setGoal(observationAt(20, 20), std::array<double, 2>{20, 20}).success) << "no model yet";
  ASSERT_TRUE(c.loadCheckpoint(saveRandomModel(dir.file("m.pt"))).success);
  auto r = c.setGoal(std::vector<uint8_t>(100), std::nullopt);
  EXPECT_FALSE(r.success);
  EXPECT_NE(r.message.find("bytes"), std::string::npos) << r.message;
  r = c.setGoal(std::vector<uint8_t>(2 * 65 * 65, 0), std::nullopt);
  EXPECT_FALSE(r.success);
  EXPECT_NE(r.message.find("empty"), std::string::npos) << r.message;
  r = c.setGoal(observationAt(20, 20), std::array<double, 2>{std::nan(""), 20});
  EXPECT_FALSE(r.success);
  EXPECT_EQ(c.mode(), MpcMode::kIdle);

  auto idle = c.tick(nullptr, 0);
  EXPECT_FALSE(idle.active);
  EXPECT_TRUE(idle.error.empty()) << "idle is not an error";

  ASSERT_TRUE(c.setGoal(observationAt(20, 20), std::array<double, 2>{20, 20}).success);
  EXPECT_EQ(c.mode(), MpcMode::kGoal);
  const auto bad = c.tick(nullptr, 7);
  EXPECT_FALSE(bad.active);
  EXPECT_NE(bad.error.find("7 bytes"), std::string::npos) << bad.error;
  const auto obs = observationAt(16, 32);
  const auto out = c.tick(obs.data(), obs.size());
  ASSERT_TRUE(out.active) << out.error;
  EXPECT_TRUE(out.replanned);
  EXPECT_TRUE(std::isfinite(out.action[0]) && std::isfinite(out.action[1]));
  EXPECT_TRUE(std::isfinite(out.latent_distance));
  EXPECT_FALSE(std::isfinite(out.probe_distance_m)) << "no probe";
  EXPECT_EQ(out.steps, 1);
  c.clearGoal();
  EXPECT_FALSE(c.tick(obs.data(), obs.size()).active);
}

TEST(MpcController, ReplansEveryNTicksAndAppliesSettings)
{
  test::TempDir dir;
  auto s = smallSettings();
  s.replan_every = 3;
  MpcController c(s);
  ASSERT_TRUE(c.loadCheckpoint(saveRandomModel(dir.file("m.pt"))).success);
  ASSERT_TRUE(c.setGoal(observationAt(40, 20), std::nullopt).success);
  const auto obs = observationAt(16, 32);
  std::vector<bool> replans;
  for (int i = 0; i < 7; ++i)
    replans.push_back(c.tick(obs.data(), obs.size()).replanned);
  EXPECT_EQ(replans, std::vector<bool>({true, false, false, true, false, false, true}));

  auto bad = s;
  bad.planner.num_samples = 0;
  EXPECT_FALSE(c.updateSettings(bad).success);
  bad = s;
  bad.planner.lambda = std::nan("");
  EXPECT_FALSE(c.updateSettings(bad).success);
  bad = s;
  bad.planner.warm_start = "sideways";
  EXPECT_FALSE(c.updateSettings(bad).success);
  auto good = s;
  good.planner.num_samples = 12;
  good.replan_every = 1;
  ASSERT_TRUE(c.updateSettings(good).success);
  const auto out = c.tick(obs.data(), obs.size());
  EXPECT_TRUE(out.replanned) << "the new re-plan interval applies at once";
  EXPECT_EQ(out.samples, 12);
  EXPECT_TRUE(c.tick(obs.data(), obs.size()).replanned);
  EXPECT_THROW(MpcController{bad}, std::invalid_argument);
}

TEST(MpcController, LiveSettingsKeepTheWarmStart)
{
  test::TempDir dir;
  const std::string model = saveRandomModel(dir.file("m.pt"));
  const auto s = smallSettings();  // warm_start shift, a re-plan every tick
  MpcController a(s), b(s);
  auto live = s;
  live.planner.num_samples = 12;
  live.planner.lambda = 0.02;
  MpcController fresh(live);
  for (auto* c : {&a, &b, &fresh})
  {
    ASSERT_TRUE(c->loadCheckpoint(model).success);
    ASSERT_TRUE(c->setGoal(observationAt(40, 20), std::nullopt).success);
  }
  const auto obs = observationAt(16, 32);
  for (int i = 0; i < 3; ++i)
  {
    const auto oa = a.tick(obs.data(), obs.size()), ob = b.tick(obs.data(), obs.size());
    ASSERT_TRUE(oa.active && ob.active) << oa.error << ob.error;
    EXPECT_LT(maxAbsDiff(oa.action, ob.action), 1e-4) << "tick " << i << ": the same settings act alike";
  }

  // An update, even to the same values, configures the planner: a rebuild would drop the nominal and the streams.
  ASSERT_TRUE(a.updateSettings(s).success);
  auto oa = a.tick(obs.data(), obs.size());
  const auto ob = b.tick(obs.data(), obs.size());
  ASSERT_TRUE(oa.active) << oa.error;
  EXPECT_LT(maxAbsDiff(oa.action, ob.action), 1e-4) << "the update restarted the planner";

  // Changed live knobs apply at the next re-plan, which continues from the warm start: it is not the first plan
  // of a controller started with those settings (what a rebuilt planner would compute).
  ASSERT_TRUE(a.updateSettings(live).success);
  oa = a.tick(obs.data(), obs.size());
  const auto of = fresh.tick(obs.data(), obs.size());
  ASSERT_TRUE(oa.active && of.active) << oa.error << of.error;
  EXPECT_TRUE(oa.replanned);
  EXPECT_EQ(oa.samples, 12);
  EXPECT_EQ(oa.steps, 5) << "the goal carries over";
  EXPECT_GT(maxAbsDiff(oa.action, of.action), 1e-2) << "the settings change restarted the planner";
  EXPECT_TRUE(a.tick(obs.data(), obs.size()).active);
}

TEST(MpcController, CheckpointSwapsNeverInterruptTicks)
{
  test::TempDir dir;
  const std::string a = saveRandomModel(dir.file("a.pt"), 16), b = saveRandomModel(dir.file("b.pt"), 24);
  MpcController c(smallSettings());
  ASSERT_TRUE(c.loadCheckpoint(a).success);
  ASSERT_TRUE(c.setGoal(observationAt(40, 20), std::array<double, 2>{40, 20}).success);
  std::atomic<bool> stop{false};
  std::atomic<int> ticks{0}, failures{0};
  std::string first_error;
  std::thread control([&] {
    const auto obs = observationAt(16, 32);
    while (!stop)
    {
      const auto out = c.tick(obs.data(), obs.size());
      if (!out.active && failures++ == 0)
        first_error = out.error;
      ++ticks;
    }
  });
  for (int i = 0; i < 6; ++i)
  {
    ASSERT_TRUE(c.loadCheckpoint(i % 2 ? a : b).success);
    EXPECT_FALSE(c.loadCheckpoint(dir.file("missing.pt")).success);
  }
  while (ticks < 20)
    std::this_thread::yield();
  stop = true;
  control.join();
  EXPECT_EQ(failures, 0) << first_error;
  EXPECT_EQ(c.mode(), MpcMode::kGoal) << "the goal carries over to the new model";
  EXPECT_EQ(c.checkpointPath(), a);
}

TEST(MpcController, AvoidModeAndMovingTargets)
{
  test::TempDir dir;
  MpcController c(smallSettings());
  ASSERT_TRUE(c.loadCheckpoint(saveRandomModel(dir.file("m.pt"))).success);
  ASSERT_TRUE(c.setAvoid(observationAt(20, 32), std::array<double, 2>{20, 32}).success);
  EXPECT_EQ(c.mode(), MpcMode::kAvoid);
  const auto obs = observationAt(16, 32);
  auto out = c.tick(obs.data(), obs.size());
  ASSERT_TRUE(out.active) << out.error;
  EXPECT_FALSE(out.goal_reached);
  ASSERT_TRUE(c.setAvoid(observationAt(22, 32), std::array<double, 2>{22, 32}, /*update_only=*/true).success);
  out = c.tick(obs.data(), obs.size());
  EXPECT_EQ(out.steps, 2) << "moving the target keeps the task";
}

TEST(MpcController, AvoidingNeedsAnAvoidTermInThePlanner)
{
  // A checkpoint whose recommended planner only reaches goals (as eval/fast.yaml's) cannot avoid: refused by name.
  test::TempDir dir;
  MppiConfig rec;
  rec.costs = {nlohmann::json{{"type", "goal"}, {"weight", 1.0}}};
  MpcController c(smallSettings());
  ASSERT_TRUE(c.loadCheckpoint(saveRandomModel(dir.file("goal_only.pt"), 16, rec.toJson())).success);
  const auto r = c.setAvoid(observationAt(20, 32), std::array<double, 2>{20, 32});
  EXPECT_FALSE(r.success);
  EXPECT_NE(r.message.find("avoid"), std::string::npos) << r.message;
  EXPECT_TRUE(c.setGoal(observationAt(20, 32), std::array<double, 2>{20, 32}).success) << "goals still work";
}

TEST(MpcController, PlansWithTheCheckpointsRecommendedPlannerUnlessAKnobIsSet)
{
  test::TempDir dir;
  MppiConfig rec;
  rec.num_samples = 48;
  rec.max_horizon = 12;
  rec.warm_start = "reference";
  const std::string ck = saveRandomModel(dir.file("rec.pt"), 16, rec.toJson());
  const auto obs = observationAt(10.0, 10.0);
  const auto tickOnce = [&](MpcController& c) {
    EXPECT_TRUE(c.setGoal(observationAt(50.0, 50.0), std::nullopt).success);
    return c.tick(obs.data(), obs.size());
  };

  // No knob set: the checkpoint's planner, as it recorded it.
  MpcController c(smallSettings());
  const auto loaded = c.loadCheckpoint(ck);
  ASSERT_TRUE(loaded.success) << loaded.message;
  EXPECT_NE(loaded.message.find("planning with its recommended planner"), std::string::npos) << loaded.message;
  ASSERT_TRUE(c.plannerInForce());
  EXPECT_EQ(c.plannerInForce()->num_samples, 48);
  EXPECT_EQ(c.plannerInForce()->warm_start, "reference");
  auto out = tickOnce(c);
  ASSERT_TRUE(out.active) << out.error;
  EXPECT_EQ(out.samples, 48);
  EXPECT_EQ(out.horizon, 12);

  // A knob set on purpose overrides it, live; the others keep the checkpoint's values.
  auto s = c.settings();
  s.horizon = 6;
  s.overrides.insert("horizon");
  ASSERT_TRUE(c.updateSettings(s).success);
  out = c.tick(obs.data(), obs.size());
  EXPECT_EQ(out.horizon, 6);
  EXPECT_EQ(out.samples, 48);

  // checkpoint_planner: false plans with the knobs alone.
  s.checkpoint_planner = false;
  ASSERT_TRUE(c.updateSettings(s).success);
  EXPECT_EQ(c.plannerInForce()->num_samples, 32);
  EXPECT_EQ(c.plannerInForce()->warm_start, "shift");

  // A checkpoint without a recommendation: the knobs, as before.
  MpcController plain(smallSettings());
  ASSERT_TRUE(plain.loadCheckpoint(saveRandomModel(dir.file("plain.pt"))).success);
  EXPECT_EQ(tickOnce(plain).samples, 32);
}

TEST(MppiPlanner, RecordsSampledActionSequencesOnRequest)
{
  auto m = model::makeWorldModel(test::tinyTwoRoomsModelConfig(/*latent=*/8, /*hidden=*/16, /*fast_channels=*/4));
  MppiConfig pc;
  pc.num_samples = 20;
  MppiPlanner p(m, data::Normalizer(), pc);
  p.setGoal(torch::zeros({1, 8}));
  auto plan = p.plan(torch::ones({1, 8}), 5);
  EXPECT_FALSE(plan.sample_actions_normalized.defined()) << "off by default";
  p.setRecordSamples(6);
  plan = p.plan(torch::ones({1, 8}), 5);
  ASSERT_TRUE(plan.sample_actions_normalized.defined());
  EXPECT_EQ(plan.sample_actions_normalized.sizes(), torch::IntArrayRef({1, 6, 5, 2}));
  EXPECT_LE(plan.sample_actions_normalized.norm(2, -1).max().item<double>(), pc.max_step + 1e-5);
}

}  // namespace control
}  // namespace pldm
