// MPC evaluation end to end: a small model trained for a few hundred steps plans easy Two-Rooms episodes to
// success; the report is complete and reproducible; ground truth only scores.

#include "pldm/envs/two_rooms/eval.h"
#include "pldm/train/trainer.h"
#include "../core/test_util.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <fstream>
#include <limits>
#include <sstream>
#include <vector>

namespace pldm
{
namespace eval
{
namespace
{
test::TempDir& runDir()
{
  static test::TempDir dir;
  return dir;
}

/// Trains the e2e model once for every test in this file (about 25 s on one core).
const train::LoadedModel& trainedModel()
{
  static train::LoadedModel m = [] {
    auto cfg = train::TrainConfig::fromFile(test::source("test/data/e2e_train.yaml"));
    train::Trainer(cfg, runDir().file("e2e"), false).run();
    return train::loadModel(runDir().file("e2e/checkpoint.pt"));
  }();
  return m;
}

plan::MppiConfig easyPlanner()
{
  plan::MppiConfig p;
  p.num_samples = 300;
  p.max_horizon = 40;
  return p;
}

EvalConfig easyEval(int episodes)
{
  EvalConfig e;
  e.episodes = episodes;
  e.max_steps = 50;
  e.level = "easy";
  e.batch_envs = episodes;
  e.record_paths = 2;
  return e;
}
}  // namespace

TEST(Eval, TrainedModelPlansEasyEpisodesToSuccess)
{
  const auto& m = trainedModel();
  std::vector<int> decided;
  const auto r = evaluateTwoRooms(m.model, m.meta.normalizer, env::TwoRoomsGeometry(), easyPlanner(), easyEval(10),
                                  nullptr, [&](int done, int total) {
                                    EXPECT_EQ(total, 10);
                                    decided.push_back(done);
                                  });
  EXPECT_EQ(r.episodes, 10);
  // Progress counts decided episodes as they are decided, never goes back, and ends at every episode.
  ASSERT_GE(decided.size(), 2u);
  EXPECT_TRUE(std::is_sorted(decided.begin(), decided.end()));
  EXPECT_EQ(decided.back(), 10);
  EXPECT_LT(decided.front(), 10);  // reported during the batch, not only at its end
  EXPECT_GE(r.success_rate, 0.7) << "success " << r.success_rate;
  EXPECT_GT(r.mean_steps_to_success, 0.0);
  EXPECT_LE(r.mean_steps_to_success, 50.0);
  EXPECT_EQ(r.replan_ms.size(), 50u);  // one planner call per step, all envs batched
  EXPECT_GT(r.replanMsMedian(), 0.0);
  EXPECT_GE(r.replanMsP95(), r.replanMsMedian());
  ASSERT_EQ(r.records.size(), 10u);
  EXPECT_EQ(r.records[0].path.size(), 51u);  // recorded: start + 50 steps
  EXPECT_TRUE(r.records[5].path.empty());    // not recorded
  for (const auto& rec : r.records)
  {
    if (rec.success)
    {
      EXPECT_LT(rec.min_distance, std::sqrt(2.0));
    }
  }
  const auto j = r.toJson();
  for (const char* k : {"success_rate", "episodes", "replan_ms_median", "replan_ms_p95", "threads",
                        "replan_ms_per_call_median", "replan_ms_per_robot_median"})
    EXPECT_TRUE(j.contains(k)) << k;
}

TEST(Eval, EpisodesAreSeededAndIndependentOfTheBatchSize)
{
  const auto& m = trainedModel();
  auto a_cfg = easyEval(4);
  auto b_cfg = easyEval(4);
  b_cfg.batch_envs = 2;
  const auto a = evaluateTwoRooms(m.model, m.meta.normalizer, env::TwoRoomsGeometry(), easyPlanner(), a_cfg, nullptr);
  const auto b = evaluateTwoRooms(m.model, m.meta.normalizer, env::TwoRoomsGeometry(), easyPlanner(), b_cfg, nullptr);
  for (int i = 0; i < 4; ++i)
  {
    EXPECT_EQ(a.records[i].start, b.records[i].start);
    EXPECT_EQ(a.records[i].goal, b.records[i].goal);
  }
  // Stopping decided episodes: until the first episode is decided the runs are the same computation, so the first
  // success is identical; later ones may differ in the last float bits (smaller batches), so only the count is
  // compared, within one.
  auto s_cfg = easyEval(4);
  s_cfg.stop_on_success = true;
  const auto s = evaluateTwoRooms(m.model, m.meta.normalizer, env::TwoRoomsGeometry(), easyPlanner(), s_cfg, nullptr);
  ASSERT_GT(a.successes, 0);
  EXPECT_LE(std::abs(s.successes - a.successes), 1);
  int first_a = 1 << 30, first_s = 1 << 30;
  for (int i = 0; i < 4; ++i)
  {
    if (a.records[i].success)
      first_a = std::min(first_a, a.records[i].steps_to_success);
    if (s.records[i].success)
      first_s = std::min(first_s, s.records[i].steps_to_success);
  }
  EXPECT_EQ(first_s, first_a);
  EXPECT_LT(s.replan_ms.size(), a.replan_ms.size() + 1);
  b_cfg.seed = 7;
  const auto c = evaluateTwoRooms(m.model, m.meta.normalizer, env::TwoRoomsGeometry(), easyPlanner(), b_cfg, nullptr);
  EXPECT_NE(a.records[0].start, c.records[0].start);
}

TEST(Eval, LatentMapHasItsMinimumAtTheGoal)
{
  trainedModel();
  const std::string csv = runDir().file("map.csv");
  auto r = test::run(test::bin("pldm_latent_map") + " --checkpoint " + runDir().file("e2e/checkpoint.pt") +
                     " --goal 45 30 --output " + csv);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  std::ifstream in(csv);
  std::string line;
  std::getline(in, line);  // header
  int rows = 0, best_x = -1, best_y = -1;
  double best = 1e9;
  while (std::getline(in, line))
  {
    std::stringstream ss(line);
    std::string tok;
    int cols = 0;
    while (std::getline(ss, tok, ','))
    {
      const double v = std::stod(tok);
      ASSERT_TRUE(std::isfinite(v));
      if (v < best)
        best = v, best_x = 5 + cols, best_y = 5 + rows;
      ++cols;
    }
    ASSERT_EQ(cols, 55);
    ++rows;
  }
  EXPECT_EQ(rows, 55);
  EXPECT_LE(std::abs(best_x - 45) + std::abs(best_y - 30), 2) << "minimum at " << best_x << ", " << best_y;
  r = test::run(test::bin("pldm_latent_map") + " --checkpoint " + runDir().file("e2e/checkpoint.pt") +
                " --goal 80 30 --output " + csv);
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.output.find("outside the free box"), std::string::npos) << r.output;
}

TEST(Eval, BadEvalConfigNamesTheKey)
{
  auto c = ConfigNode::loadString("eval: {episodes: 0}\n", "e.yaml");
  EXPECT_THROW(EvalConfig::fromConfig(c.child("eval")), ConfigError);
  auto d = ConfigNode::loadString("eval: {level: hard}\n", "e.yaml");
  EXPECT_THROW(EvalConfig::fromConfig(d.child("eval")), ConfigError);
  EXPECT_THROW(train::LocationProbe("/nonexistent/probe.pt"), std::runtime_error);
}

TEST(Eval, EverySettingIsDeclaredOnceWithADocAndARange)
{
  const auto& rows = EvalConfig::params().all();
  EXPECT_EQ(rows.size(), 10u);
  for (const auto& r : rows)
  {
    EXPECT_FALSE(r.doc.empty()) << "eval." << r.name;
    EXPECT_EQ(r.why(r.def), "") << "eval." << r.name;
  }
  // A default-constructed config holds the table's defaults (the paper's protocol).
  const EvalConfig d;
  EXPECT_EQ(d.episodes, 100);
  EXPECT_EQ(d.max_steps, 200);
  EXPECT_EQ(d.level, "medium");
  EXPECT_EQ(d.seed, 42u);
  EXPECT_DOUBLE_EQ(d.success_distance, 1.41421356237);
  EXPECT_FALSE(d.stop_on_success);
  EXPECT_EQ(EvalConfig::params().check(d), "");

  // One JSON key per row, with its type: reports store this, so the seed stays unsigned.
  const auto j = d.toJson();
  EXPECT_EQ(j.size(), rows.size());
  for (const auto& r : rows)
    EXPECT_TRUE(j.contains(r.name)) << r.name;
  EXPECT_TRUE(j.at("seed").is_number_unsigned());
  EXPECT_TRUE(j.at("max_steps").is_number_integer());
  EXPECT_TRUE(j.at("success_distance").is_number_float());
  EXPECT_TRUE(j.at("stop_on_success").is_boolean());
  EXPECT_TRUE(j.at("level").is_string());

  // Reading the JSON back gives the same settings.
  EvalConfig e = easyEval(7);
  e.seed = static_cast<uint64_t>(std::numeric_limits<int64_t>::max());
  e.stop_on_success = true;
  const auto back = EvalConfig::fromConfig(ConfigNode::loadString(e.toJson().dump(), "eval.json"));
  EXPECT_EQ(back.seed, e.seed);
  EXPECT_EQ(back.toJson(), e.toJson());

  // A value out of a row's range names the key.
  auto err = [](const std::string& yaml) {
    return test::errorOf([&] { EvalConfig::fromConfig(ConfigNode::loadString(yaml, "e.yaml").child("eval")); });
  };
  EXPECT_NE(err("eval: {max_steps: 0}\n").find("eval.max_steps"), std::string::npos);
  EXPECT_NE(err("eval: {seed: -1}\n").find("eval.seed"), std::string::npos);
  EXPECT_NE(err("eval: {success_distance: 0}\n").find("eval.success_distance"), std::string::npos);
  EXPECT_NE(err("eval: {level: hard}\n").find("eval.level"), std::string::npos);
}

TEST(Eval, ObservationsAreEncodedWithTheTrainingNormaliser)
{
  const auto& m = trainedModel();
  std::vector<uint8_t> obs(2 * 65 * 65);
  env::renderObservation(env::TwoRoomsGeometry(), Eigen::Vector2d(20, 30), obs.data());
  auto model = m.model;
  const auto z = encodeObservations(model, m.meta.normalizer, obs.data(), 1, 65);
  std::vector<float> norm(2 * 65 * 65);
  m.meta.normalizer.normalizeObservation(obs.data(), 2, 65 * 65, norm.data());
  torch::NoGradGuard ng;
  const auto direct = model->encode(torch::from_blob(norm.data(), {1, 2, 65, 65}).contiguous(torch::MemoryFormat::ChannelsLast));
  EXPECT_TRUE(torch::allclose(z, direct, 1e-5, 1e-5));
}

}  // namespace eval
}  // namespace pldm
