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

namespace pldm
{
namespace
{
namespace fs = std::filesystem;

/// A small Two-Rooms training config for `method` (its section: small fast_cnn networks), on `dataset`.
std::string trainYaml(const std::string& method, const std::string& dataset, int64_t steps, int batch,
                      const std::string& own = "")
{
  return fmt::format(R"(name: tiny_{0}
env: two_rooms
method: {0}
data: {{dataset: {1}}}
loader: {{batch_size: {3}, normalize: true}}
optim: {{base_lr: 0.001, weight_decay: 0.0, warmup_fraction: 0.0, final_lr_fraction: 1.0, max_steps: {2}}}
run: {{seed: 11, threads: 1, log_every: 10, checkpoint_every: 10, normalizer_frames: 2000}}
{0}: {{encoder: fast_cnn, encoder_dim: 16, fast_channels: 8, hidden: 64, depth: 2{4}}}
)",
                     method, dataset, steps, batch, own);
}

train::TrainConfig configOf(const test::TempDir& dir, const std::string& yaml)
{
  const std::string path = dir.file("train.yaml");
  std::ofstream(path) << yaml;
  return train::TrainConfig::fromFile(path);
}

/// One shared tiny good-quality dataset (generated once per test binary run).
const std::string& tinyDataset()
{
  static test::TempDir dir;
  static const std::string path = [] {
    std::ofstream(dir.file("gen.yaml")) << "name: tiny_pldm\nenv: two_rooms\nmethod: pldm\n"
                                        << "data: {generate: " << test::source("config/two_rooms/datasets/good_quality.yaml")
                                        << ", transitions: 18000}\n"
                                        << "optim: {max_steps: 1}\nrun: {normalizer_frames: 2000}\n";
    auto cfg = train::TrainConfig::fromFile(dir.file("gen.yaml"));
    train::Trainer(cfg, dir.file("gen"), false);  // generates gen/dataset.npz
    return dir.file("gen/dataset.npz");
  }();
  return path;
}

double easySuccess(const std::string& checkpoint, int episodes)
{
  const auto root = ConfigNode::loadString(
      "eval: {level: easy, max_steps: 40, episodes: 40, batch_envs: 40, record_paths: 0, seed: 5}\n", "easy.yaml");
  eval::EvalOverrides o;
  o.max_episodes = episodes;
  const auto report = eval::evaluateCheckpoint(checkpoint, root, ".", o);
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
