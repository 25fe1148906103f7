// Every baseline end to end on Two-Rooms: trained by the generic trainer (an interrupted run resumes to the same
// weights), evaluated by the one evaluator on PLDM's eval config, refused where a config or checkpoint is wrong, and
// better than untrained on easy goals.

#include "pldm/common/config.h"
#include "pldm/envs/registry.h"
#include "pldm/eval/checkpoint_eval.h"
#include "pldm/methods/registry.h"
#include "pldm/plan/mpc_env.h"
#include "pldm/train/checkpoint.h"
#include "pldm/train/trainer.h"
#include "../core/test_util.h"

#include <gtest/gtest.h>

#include <atomic>
#include <filesystem>
#include <fstream>
#include <map>

namespace pldm
{
namespace
{
namespace fs = std::filesystem;

/// A small Two-Rooms training config for `method` (its section: small fast_cnn networks), on `dataset`.
std::string trainYaml(const std::string& method, const std::string& dataset, int64_t steps, int batch,
                      const std::string& own = "",
                      const std::string& nets = "encoder_dim: 16, fast_channels: 8, hidden: 64")
{
  return fmt::format(R"(name: tiny_{0}
env: two_rooms
method: {0}
data: {{dataset: {1}}}
loader: {{batch_size: {3}, normalize: true}}
optim: {{base_lr: 0.001, weight_decay: 0.0, warmup_fraction: 0.0, final_lr_fraction: 1.0, max_steps: {2}}}
run: {{seed: 11, threads: 1, log_every: 10, checkpoint_every: 10, normalizer_frames: 2000}}
{0}: {{encoder: fast_cnn, {5}, depth: 2{4}}}
)",
                     method, dataset, steps, batch, own, nets);
}

train::TrainConfig configOf(const test::TempDir& dir, const std::string& yaml)
{
  const std::string path = dir.file("train.yaml");
  std::ofstream(path) << yaml;
  return train::TrainConfig::fromFile(path);
}

/// A good-quality dataset of `transitions` rows, generated once per size and test binary run.
std::string dataset(int transitions)
{
  static test::TempDir dir;
  static std::map<int, std::string> made;
  if (made.count(transitions))
    return made[transitions];
  const std::string name = fmt::format("gen{}", transitions);
  std::ofstream(dir.file(name + ".yaml")) << "name: tiny_pldm\nenv: two_rooms\nmethod: pldm\n"
                                          << "data: {generate: "
                                          << test::source("config/two_rooms/datasets/good_quality.yaml")
                                          << ", transitions: " << transitions << "}\n"
                                          << "optim: {max_steps: 1}\nrun: {normalizer_frames: 2000}\n";
  auto cfg = train::TrainConfig::fromFile(dir.file(name + ".yaml"));
  train::Trainer(cfg, dir.file(name), false);  // generates <name>/dataset.npz
  return made[transitions] = dir.file(name + "/dataset.npz");
}

const std::string& tinyDataset()
{
  static const std::string path = dataset(18000);
  return path;
}

double easySuccess(const std::string& checkpoint, int episodes, int max_steps = 40)
{
  const auto root = ConfigNode::loadString(
      fmt::format("eval: {{level: easy, max_steps: {}, episodes: 40, batch_envs: 40, record_paths: 0, seed: 5}}\n",
                  max_steps),
      "easy.yaml");
  eval::EvalOverrides o;
  o.max_episodes = episodes;
  const auto report = eval::evaluateCheckpoint(checkpoint, root, ".", o);
  EXPECT_EQ(report.at("episodes").get<int>(), episodes);
  EXPECT_EQ(report.at("method"), train::readCheckpointMeta(checkpoint).method);
  return report.at("success_rate").get<double>();
}

const char* kMethods[] = {"gcbc", "gciql", "hiql", "crl", "hilp"};
}  // namespace

TEST(Baselines, EveryMethodTrainsResumesExactlyAndEvaluates)
{
  for (const std::string m : kMethods)
  {
    SCOPED_TRACE(m);
    test::TempDir dir;
    const auto cfg = configOf(dir, trainYaml(m, tinyDataset(), 20, 8));
    // Uninterrupted.
    const auto full = train::Trainer(cfg, dir.file("full"), false).run();
    ASSERT_FALSE(full.interrupted);
    // Interrupted after the step-10 checkpoint, then resumed: a batch depends only on (seed, step), so the weights
    // end where the uninterrupted run's did.
    std::atomic<bool> stop{false};
    const auto part = train::Trainer(cfg, dir.file("cut"), false).run(&stop, [&](const train::TrainProgress& p) {
      if (p.step == 10)
        stop = true;
    });
    ASSERT_TRUE(part.interrupted);
    train::Trainer(cfg, dir.file("cut"), true).run();
    EXPECT_EQ(train::readCheckpointMeta(dir.file("cut/checkpoint.pt")).weights_checksum,
              train::readCheckpointMeta(full.checkpoint).weights_checksum);
    EXPECT_EQ(train::readCheckpointMeta(full.checkpoint).method, m);
    // The one evaluator, with the environment's tasks, runs the policy.
    const double s = easySuccess(full.checkpoint, 8);
    EXPECT_GE(s, 0.0);
    EXPECT_LE(s, 1.0);
  }
}

// The acceptance test of the methods that learn within a unit test's budget: trained briefly on a small good-quality
// dataset (1500 updates of small networks, about 20 s each on 2 cores), a method reaches easy goals (16 steps away,
// 100-step budget) far more often than after one update. Measured (AMD EPYC, 2 cores): GCBC 0 -> 88 %, GCIQL
// 0 -> 65 %, CRL 2 -> 15 %. HIQL and HILP learn too slowly for this budget (0 % here; 82 % and 5 % on easy goals
// after 1500 and 4000 updates at the CPU-scale configs): their learning is measured by the Two-Rooms comparison
// (docs/results.md).
TEST(Baselines, GcbcGciqlAndCrlLearnToReachEasyGoals)
{
  const int steps = 1500;
  const std::string nets = "encoder_dim: 32, fast_channels: 16, hidden: 128";
  const std::vector<std::pair<std::string, double>> margins = {{"gcbc", 0.4}, {"gciql", 0.3}, {"crl", 0.05}};
  for (const auto& [m, margin] : margins)
  {
    SCOPED_TRACE(m);
    test::TempDir dir;
    const auto data = dataset(90000);
    const auto untrained =
        train::Trainer(configOf(dir, trainYaml(m, data, 1, 64, "", nets)), dir.file("u"), false).run();
    const auto trained =
        train::Trainer(configOf(dir, trainYaml(m, data, steps, 64, "", nets)), dir.file("t"), false).run();
    const double before = easySuccess(untrained.checkpoint, 40, 100), after = easySuccess(trained.checkpoint, 40, 100);
    std::printf("[ learns   ] %s: easy goals %.0f %% untrained, %.0f %% after %d updates\n", m.c_str(), 100 * before,
                100 * after, steps);
    EXPECT_GE(after, before + margin);
  }
}

TEST(Baselines, EveryShippedBaselineConfigParses)
{
  int n = 0;
  for (const auto& e : fs::recursive_directory_iterator(test::source("config/two_rooms/train/baselines")))
  {
    if (e.path().extension() != ".yaml")
      continue;
    SCOPED_TRACE(e.path().string());
    const auto cfg = train::TrainConfig::fromFile(e.path().string());
    EXPECT_FALSE(cfg.method_settings.is_null());
    EXPECT_GT(cfg.optim.max_steps, 0);
    ++n;
  }
  EXPECT_EQ(n, 10);  // five methods at CPU scale and at OGBench's
}

TEST(Baselines, BadConfigsAndCheckpointsNameTheProblem)
{
  test::TempDir dir;
  auto error = [&](const std::string& yaml) {
    try
    {
      configOf(dir, yaml);
    }
    catch (const std::exception& e)
    {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_NE(error(trainYaml("gciql", tinyDataset(), 20, 8, ", expectile: 2.0")).find("expectile"), std::string::npos);
  EXPECT_NE(error(trainYaml("gciql", tinyDataset(), 20, 8, ", expectilee: 0.7")).find("expectilee"), std::string::npos);
  EXPECT_NE(error(trainYaml("hiql", tinyDataset(), 20, 8, ", actor_p_randomgoal: 0.5")).find("actor goals"),
            std::string::npos);
  EXPECT_NE(error(trainYaml("gcbc", tinyDataset(), 0, 8)).find("max_steps"), std::string::npos);
  // A knob of another method is unknown here.
  EXPECT_NE(error(trainYaml("gcbc", tinyDataset(), 20, 8, ", expectile: 0.7")).find("expectile"), std::string::npos);

  // Resuming a checkpoint of another method is refused by name.
  const auto cfg = configOf(dir, trainYaml("gcbc", tinyDataset(), 10, 8));
  train::Trainer(cfg, dir.file("run"), false).run();
  const auto other = configOf(dir, trainYaml("crl", tinyDataset(), 10, 8));
  try
  {
    train::Trainer(other, dir.file("run"), true);
    FAIL() << "no error";
  }
  catch (const std::exception& e)
  {
    EXPECT_NE(std::string(e.what()).find("a checkpoint of method `gcbc`"), std::string::npos) << e.what();
  }
  // An agent of another method refuses the checkpoint by name.
  methods::AgentRequest r;
  r.checkpoint = dir.file("run/checkpoint.pt");
  const auto meta = train::readCheckpointMeta(r.checkpoint);
  r.io = envs::registry().at("two_rooms").io(meta.config, meta.normalizer, plan::MpcUnits{});
  try
  {
    methods::registry().at("gciql").make_agent(r);
    FAIL() << "no error";
  }
  catch (const std::exception& e)
  {
    EXPECT_NE(std::string(e.what()).find("a checkpoint of method `gcbc`, not `gciql`"), std::string::npos) << e.what();
  }
}
}  // namespace pldm
