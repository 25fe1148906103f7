// Maze world-model learning: the window loader (shapes, content, determinism, bounded memory, bad settings), the
// trainer on the maze for a few steps with a checkpoint round trip and resume, the evaluator on easy trials with a
// scripted planner and with a tiny model + MPPI, the tools end to end, and every bad input (a checkpoint for another
// env, wrong observation sizes, bad knobs).

#include "pldm/envs/point_maze/generator.h"
#include "pldm/envs/point_maze/loader.h"
#include "pldm/envs/point_maze/eval.h"
#include "pldm/train/checkpoint.h"
#include "pldm/envs/registry.h"
#include "pldm/train/trainer.h"
#include "../learning/model_test_util.h"
#include "test_util.h"

#include <gtest/gtest.h>

#include <fstream>
#include <tuple>
#include <utility>
#include <vector>

namespace pldm
{
namespace
{
using data::LoaderConfig;
using data::MazeDataset;
using data::MazeWindowBatch;
using data::MazeWindowLoader;

std::shared_ptr<const MazeDataset> tinyDataset()
{
  static std::shared_ptr<const MazeDataset> ds = [] {
    data::MazeDatasetConfig c;
    c.layouts = {env::MazeLayout::parse("####/#OOO/OO#O/#O#O"), env::MazeLayout::parse("OO##/#OOO/OOOO/OO##")};
    c.episode_length = 20;
    c.transitions = 2 * 3 * 20;  // 3 episodes per layout
    c.batch_envs = 4;
    c.seed = 5;
    return std::make_shared<const MazeDataset>(data::generateMazeDataset(c));
  }();
  return ds;
}

LoaderConfig loaderConfig(int window, int batch)
{
  LoaderConfig lc;
  lc.window = window;
  lc.batch_size = batch;
  lc.normalize = false;
  lc.seed = 7;
  return lc;
}

using test::errorOf;

TEST(MazeWindowLoader, ShapesAndContentMatchTheDatasetAndTheRenderer)
{
  const auto ds = tinyDataset();
  MazeWindowLoader loader(ds, {}, {}, loaderConfig(5, 4));
  EXPECT_EQ(loader.windowsPerEpisode(), 20 + 1 - 5);  // the last frame is never used, as in the reference
  EXPECT_EQ(loader.numWindows(), 6 * 16);
  EXPECT_EQ(loader.batchesPerEpoch(), 6 * 16 / 4);
  MazeWindowBatch b;
  loader.fill({0, 17, 95}, b);
  ASSERT_EQ(b.batch, 3);
  EXPECT_EQ(b.window, 5);
  EXPECT_EQ(b.size, 64);
  EXPECT_EQ(b.images.size(), 3u * 5 * 3 * 64 * 64);
  EXPECT_EQ(b.velocities.size(), 3u * 5 * 2);
  EXPECT_EQ(b.positions.size(), 3u * 5 * 2);
  EXPECT_EQ(b.actions.size(), 3u * 4 * 2);
  // Window 17 = episode 1, offset 1; window 95 = episode 5, offset 15 (its last frame is frame 19).
  data::MazeFrameRenderer renderer(*ds, {}, {});
  std::vector<uint8_t> frame(3 * 64 * 64);
  const int64_t eps[3] = {0, 1, 5};
  const int offs[3] = {0, 1, 15};
  for (int i = 0; i < 3; ++i)
    for (int t = 0; t < 5; ++t)
    {
      const float* s = ds->state(eps[i], offs[i] + t);
      EXPECT_EQ(b.positions[(i * 5 + t) * 2], s[0]);
      EXPECT_EQ(b.positions[(i * 5 + t) * 2 + 1], s[1]);
      EXPECT_EQ(b.velocities[(i * 5 + t) * 2], s[2]);
      EXPECT_EQ(b.velocities[(i * 5 + t) * 2 + 1], s[3]);
      if (t < 4)
      {
        EXPECT_EQ(b.actions[(i * 4 + t) * 2 + 1], ds->action(eps[i], offs[i] + t)[1]);
      }
      renderer.render(eps[i], offs[i] + t, frame.data());
      EXPECT_EQ(0, std::memcmp(frame.data(), b.images.data() + (i * 5 + t) * frame.size(), frame.size()))
          << "window " << i << " frame " << t;
    }
  // Frames of one window differ (the agent moves), so the check above cannot pass on a constant image.
  EXPECT_NE(0, std::memcmp(b.images.data(), b.images.data() + 4 * frame.size(), frame.size()));
  EXPECT_THROW(loader.fill({96}, b), std::out_of_range);
}

TEST(MazeWindowLoader, EpochsAreDeterministicCoverEveryWindowAndReuseTheirBuffers)
{
  const auto ds = tinyDataset();
  MazeWindowLoader a(ds, {}, {}, loaderConfig(5, 8)), b(ds, {}, {}, loaderConfig(5, 8));
  MazeWindowBatch ba, bb;
  std::vector<int64_t> seen;
  const uint8_t* images = nullptr;
  a.startEpoch(3);
  b.startEpoch(3);
  while (a.next(ba))
  {
    ASSERT_TRUE(b.next(bb));
    EXPECT_EQ(ba.window_ids, bb.window_ids);
    EXPECT_EQ(ba.images, bb.images);
    if (!images)
      images = ba.images.data();
    EXPECT_EQ(images, ba.images.data()) << "a batch reallocated its image buffer";
    seen.insert(seen.end(), ba.window_ids.begin(), ba.window_ids.end());
  }
  EXPECT_FALSE(b.next(bb));
  std::sort(seen.begin(), seen.end());
  ASSERT_EQ(seen.size(), 96u);
  for (int64_t i = 0; i < 96; ++i)
    EXPECT_EQ(seen[static_cast<size_t>(i)], i);
  // Another epoch gives another order; skipBatches resumes exactly.
  a.startEpoch(4);
  a.next(ba);
  b.startEpoch(3);
  b.next(bb);
  EXPECT_NE(ba.window_ids, bb.window_ids);
  a.startEpoch(4);
  a.skipBatches(0);
  MazeWindowBatch first;
  a.next(first);
  EXPECT_EQ(first.window_ids, ba.window_ids);
  // Memory: the loader holds states only (no frames), the batch exactly one batch of frames.
  EXPECT_TRUE(a.dataset().images.empty());
  EXPECT_EQ(ba.images.size(), 8u * 5 * 3 * 64 * 64);
}

TEST(MazeWindowLoader, BadSettingsAreRejectedNamingTheKnob)
{
  const auto ds = tinyDataset();
  auto lc = loaderConfig(5, 4);
  lc.normalize = true;
  EXPECT_NE(errorOf([&] { MazeWindowLoader(ds, {}, {}, lc); }).find("loader.normalize"), std::string::npos);
  EXPECT_NE(errorOf([&] { MazeWindowLoader(ds, {}, {}, loaderConfig(21, 4)); }).find("loader.window"), std::string::npos);
  EXPECT_NE(errorOf([&] { MazeWindowLoader(ds, {}, {}, loaderConfig(5, 1000)); }).find("fewer than one batch"),
            std::string::npos);
}

// ------------------------------------------------------------------------------------------------------------
const char* kTinyTrain = R"(name: tiny_maze
env: point_maze
data:
  generate: %DATASETS%/maze_5maps_tiny.yaml
  transitions: 1000
loader: {window: 4, batch_size: 8, seed: 0, normalize: false}
model: {encoder: maze_cnn, predictor: mlp, input_channels: 3, image_size: 64, action_dim: 2, proprio_dim: 2,
        latent_dim: 8, hidden: 16, fast_channels: 8}
loss: {std: 35.026, cov: 11.925, std_t: 2.9199, sim_t: 0.10193, idm: 5.3964, propio: 1.4108, vicreg_channels: 8}
optim: {base_lr: 0.004, epochs: 1, extra_epoch: false, max_steps: %STEPS%}
run: {seed: 1, threads: 1, log_every: 1, checkpoint_every: 100}
probe: {enabled: true, epochs: 1, batches_per_epoch: 2, eval_batches: 1}
)";

std::string tinyTrainYaml(int steps, const std::string& extra_replace_from = "", const std::string& to = "")
{
  std::string s = kTinyTrain;
  auto sub = [&](const std::string& a, const std::string& b) {
    const auto p = s.find(a);
    if (p != std::string::npos)
      s.replace(p, a.size(), b);
  };
  sub("%DATASETS%", test::source("config/point_maze/datasets"));
  sub("%STEPS%", std::to_string(steps));
  if (!extra_replace_from.empty())
    sub(extra_replace_from, to);
  return s;
}

train::TrainConfig configFromYaml(const std::string& yaml)
{
  ConfigNode root = ConfigNode::loadString(yaml, "test.yaml");
  auto c = train::TrainConfig::fromConfig(root, ".");
  root.checkNoUnknownKeys();
  return c;
}

TEST(MazeTrainer, TrainsAFewStepsRoundTripsItsCheckpointAndResumes)
{
  test::TempDir dir;
  const std::string out = dir.file("run");
  {
    train::Trainer t(configFromYaml(tinyTrainYaml(3)), out, false);
    const auto r = t.run();
    EXPECT_EQ(r.steps, 3);
    ASSERT_TRUE(r.final_losses.count("propio"));
    for (const auto& kv : r.final_losses)
      EXPECT_TRUE(std::isfinite(kv.second)) << kv.first;
  }
  const auto lm = train::loadModel(out + "/checkpoint.pt");
  EXPECT_EQ(lm.meta.env, "point_maze");
  EXPECT_EQ(lm.meta.step, 3);
  ASSERT_TRUE(lm.meta.config.contains("maze"));
  EXPECT_EQ(lm.meta.config["maze"]["layouts"].size(), 5u);
  EXPECT_EQ(lm.meta.config["maze"]["transitions"].get<int64_t>(), 1000);
  EXPECT_EQ(lm.model->latentShape(), std::vector<int64_t>({10}));
  EXPECT_TRUE(std::filesystem::exists(out + "/probe.pt"));
  EXPECT_TRUE(std::filesystem::exists(out + "/dataset.npz"));
  // The restored model encodes a rendered frame deterministically and appends the velocity unchanged.
  std::vector<uint8_t> frame(3 * 64 * 64, 100);
  const float vel[2] = {1.5f, -2.f};
  auto m = lm.model;
  const auto z = eval::encodeMazeObservations(m, frame.data(), vel, 1, 64);
  EXPECT_FLOAT_EQ(z[0][8].item<float>(), 1.5f);
  EXPECT_FLOAT_EQ(z[0][9].item<float>(), -2.f);
  const auto lm2 = train::loadModel(out + "/checkpoint.pt");
  auto m2 = lm2.model;
  EXPECT_TRUE(torch::equal(z, eval::encodeMazeObservations(m2, frame.data(), vel, 1, 64)));
  // Resume to 5 steps (the cached dataset is reused).
  {
    train::Trainer t(configFromYaml(tinyTrainYaml(5)), out, true);
    EXPECT_EQ(t.run().steps, 5);
  }
  EXPECT_EQ(train::readCheckpointMeta(out + "/checkpoint.pt").step, 5);
}

/// Trains a shipped maze config for `steps` steps on the tiny data at a small batch, into `dir`/run.
train::TrainResult trainTiny(train::TrainConfig c, int steps, const test::TempDir& dir)
{
  c.generate = test::source("config/point_maze/datasets/maze_5maps_tiny.yaml");
  c.generate_transitions = 1000;
  c.loader.window = 3;
  c.loader.batch_size = 4;
  c.optim.max_steps = steps;
  c.probe.enabled = false;
  train::Trainer t(c, dir.file("run"), false);
  return t.run();
}

TEST(MazeTrainer, FaithfulConfigParsesAndItsModelTrainsOneStep)
{
  auto c = train::TrainConfig::fromFile(test::source("config/point_maze/train/faithful_5maps.yaml"));
  EXPECT_EQ(c.model.encoder, "menet6");
  EXPECT_DOUBLE_EQ(c.loss.std, 35.026);
  EXPECT_EQ(c.loader.window, 15);
  auto fast = train::TrainConfig::fromFile(test::source("config/point_maze/train/fast_5maps.yaml"));
  EXPECT_EQ(fast.model.encoder, "maze_cnn");
  {
    // The parameter counts docs/envs/point_maze.md states for the fast model.
    auto m = model::makeWorldModel(fast.model);
    EXPECT_EQ(m->encoderParameters(), 88896);
    EXPECT_EQ(m->totalParameters(), 114530);
    EXPECT_EQ(m->latentShape(), std::vector<int64_t>({34}));
  }
  // One step of MeNet6 + conv on the tiny data, at a small batch (the real batch is 128 x 15 frames).
  test::TempDir dir;
  const auto r = trainTiny(c, 1, dir);
  EXPECT_EQ(r.steps, 1);
  EXPECT_TRUE(std::isfinite(r.final_losses.at("total")));
  const auto lm = train::loadModel(dir.file("run/checkpoint.pt"));
  EXPECT_EQ(lm.model->encoderParameters(), 33296);
}

TEST(MazeTrainer, SpatialConfigParsesAndItsModelTrainsAndReloads)
{
  auto c = train::TrainConfig::fromFile(test::source("config/point_maze/train/spatial_5maps.yaml"));
  EXPECT_EQ(c.model.encoder, "maze_spatial");
  EXPECT_EQ(c.loss.vicreg_channels, 4);
  {
    // The parameter counts docs/envs/point_maze.md states for the spatial model.
    auto m = model::makeWorldModel(c.model);
    EXPECT_EQ(m->encoderParameters(), 4844);
    EXPECT_EQ(m->totalParameters(), 4844 + 1270);
    EXPECT_EQ(m->latentShape(), std::vector<int64_t>({6, 6, 6}));
  }
  test::TempDir dir;
  const auto r = trainTiny(c, 2, dir);
  EXPECT_EQ(r.steps, 2);
  EXPECT_TRUE(std::isfinite(r.final_losses.at("propio")));
  const auto lm = train::loadModel(dir.file("run/checkpoint.pt"));
  EXPECT_EQ(lm.model->config().spatial_side, 6);
  EXPECT_EQ(lm.model->latentShape(), std::vector<int64_t>({6, 6, 6}));
}

TEST(MazeTrainer, SpatialPoolConfigParsesAndItsModelTrainsAndReloads)
{
  auto c = train::TrainConfig::fromFile(test::source("config/point_maze/train/spatial_pool_5maps.yaml"));
  EXPECT_EQ(c.model.predictor, "cell_pool");
  EXPECT_EQ(c.model.spatial_pool, "s2d");
  EXPECT_DOUBLE_EQ(c.loss.std_t, 60.0);
  {
    // The parameter counts docs/envs/point_maze.md states for spatial v2.
    auto m = model::makeWorldModel(c.model);
    EXPECT_EQ(m->encoderParameters(), 5036);
    EXPECT_EQ(m->totalParameters(), 5036 + 1974);
  }
  test::TempDir dir;
  const auto r = trainTiny(c, 2, dir);
  EXPECT_EQ(r.steps, 2);
  EXPECT_TRUE(std::isfinite(r.final_losses.at("propio")));
  const auto lm = train::loadModel(dir.file("run/checkpoint.pt"));
  EXPECT_EQ(lm.model->config().spatial_pool, "s2d");
  EXPECT_EQ(lm.model->config().predictor, "cell_pool");
  EXPECT_EQ(lm.model->latentShape(), std::vector<int64_t>({6, 6, 6}));
}

TEST(MazeTrainer, BadConfigsAndMismatchedCheckpointsFailClearly)
{
  auto cfgError = [](const std::string& yaml) {
    return errorOf([&] { configFromYaml(yaml); });
  };
  EXPECT_NE(cfgError(tinyTrainYaml(1, "encoder: maze_cnn, predictor: mlp", "encoder: impala, predictor: gru"))
                .find("model.encoder"),
            std::string::npos);
  EXPECT_NE(cfgError(tinyTrainYaml(1, "normalize: false", "normalize: true")).find("loader.normalize"),
            std::string::npos);
  EXPECT_NE(cfgError(tinyTrainYaml(1, "encoder: maze_cnn, predictor: mlp", "encoder: maze_cnn, predictor: gru"))
                .find("predictor"),
            std::string::npos);
  test::TempDir dir;
  // Wrong observation size for the maze's 3 x 64 x 64 frames.
  const auto bad_size = errorOf([&] {
    train::Trainer(configFromYaml(tinyTrainYaml(1, "image_size: 64", "image_size: 65")), dir.file("a"), false);
  });
  EXPECT_NE(bad_size.find("image_size = 65"), std::string::npos) << bad_size;
  // An environment nobody registered is named, with the ones that are.
  const auto unknown = cfgError(tinyTrainYaml(1, "env: point_maze", "env: moon_base"));
  EXPECT_NE(unknown.find("env = moon_base is not a registered environment"), std::string::npos) << unknown;
  EXPECT_NE(unknown.find("point_maze"), std::string::npos) << unknown;
  // Resuming a maze config from a Two-Rooms checkpoint.
  const model::ModelConfig mc = test::tinyTwoRoomsModelConfig();
  auto m = model::makeWorldModel(mc);
  train::CheckpointMeta meta;
  meta.env = "two_rooms";
  meta.config = {{"model", mc.toJson()}};
  std::filesystem::create_directories(dir.file("c"));
  train::saveCheckpoint(dir.file("c/checkpoint.pt"), m, nullptr, nullptr, meta);
  const auto wrong_env = errorOf([&] {
    train::Trainer(configFromYaml(tinyTrainYaml(1)), dir.file("c"), true);
  });
  EXPECT_NE(wrong_env.find("two_rooms"), std::string::npos) << wrong_env;
  // pldm_eval refuses it too.
  const auto r = test::run(test::bin("pldm_eval") + " --checkpoint " + dir.file("c/checkpoint.pt") + " --config " +
                           test::source("config/point_maze/eval/mpc_heldout.yaml") + " --output " + dir.file("r.json"));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find("is a two_rooms checkpoint"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("trials"), std::string::npos) << r.output;  // the maze key Two-Rooms does not read
  // A model that does not take 64 x 64 RGB frames.
  EXPECT_THROW(eval::encodeMazeObservations(m, std::vector<uint8_t>(3 * 64 * 64).data(), nullptr, 1, 64),
               std::invalid_argument);
}

// ------------------------------------------------------------------------------------------------------------
/// Executes a fixed action, whatever the latents: isolates the evaluation loop from the model.
class ScriptedPlanner : public plan::Planner
{
public:
  explicit ScriptedPlanner(std::vector<std::array<float, 2>> per_env) : per_env_(std::move(per_env)) {}
  void reset(int n) override { n_ = n; ++resets; }
  plan::Plan plan(const torch::Tensor& z0, int horizon, int) override
  {
    EXPECT_EQ(z0.size(0), n_);
    horizons.push_back(horizon);
    plan::Plan p;
    p.actions = torch::zeros({n_, horizon, 2});
    for (int i = 0; i < n_; ++i)
    {
      p.actions.select(0, i).select(1, 0).fill_(per_env_[static_cast<size_t>(i)][0]);
      p.actions.select(0, i).select(1, 1).fill_(per_env_[static_cast<size_t>(i)][1]);
    }
    p.actions_normalized = p.actions;
    return p;
  }
  void setGoal(const torch::Tensor& g) override { EXPECT_EQ(g.size(0), n_); }
  void setAvoid(const torch::Tensor&) override {}
  const plan::PlannerTiming& lastTiming() const override { return timing_; }
  std::vector<int> horizons;
  int resets = 0;

private:
  std::vector<std::array<float, 2>> per_env_;
  int n_ = 0;
  plan::PlannerTiming timing_;
};

model::WorldModel tinyMazeModel()
{
  torch::manual_seed(0);
  return model::makeWorldModel(test::tinyMazeModelConfig());
}

std::vector<env::MazeTrial> corridorTrials()
{
  // Key row i = 2 of `####/#OOO/...` (`##OOO#`) is open at j = 2..4: a straight corridor along +y.
  env::MazeTrial a;
  a.layout = env::MazeLayout::parse("####/#OOO/OO#O/#O#O").key();
  a.start = env::cellCentre({2, 2});
  a.goal = env::cellCentre({2, 4});
  a.group = "easy";
  env::MazeTrial b = a;
  b.group = "still";
  return {a, b};
}

TEST(MazeEval, ScriptedPlannerReachesAnEasyGoalAndStandingStillDoesNot)
{
  auto model = tinyMazeModel();
  ScriptedPlanner planner({{{0.f, 1.f}}, {{0.f, 0.f}}});
  eval::MazeEvalConfig cfg;
  cfg.max_steps = 40;
  cfg.replan_every = 4;
  cfg.single_env_timing = 0;
  const auto trials = corridorTrials();
  std::vector<std::pair<int, int>> progress;
  const auto r = eval::evaluateMaze(model, planner, trials, cfg, 100, {}, {},
                                    [&](int done, int total) { progress.emplace_back(done, total); });
  ASSERT_EQ(r.episodes, 2);
  ASSERT_EQ(progress.size(), 40u);  // one call per agent step of the (single) batch
  EXPECT_EQ(progress.front(), std::make_pair(2, 80));
  EXPECT_EQ(progress.back(), std::make_pair(80, 80));
  EXPECT_TRUE(r.records[0].success);
  EXPECT_GT(r.records[0].steps_to_success, 0);
  EXPECT_LT(r.records[0].min_distance, 0.5);
  EXPECT_FALSE(r.records[1].success);
  EXPECT_NEAR(r.records[1].min_distance, 2.0, 1e-6);  // never moved: the cell centres are 2 apart
  EXPECT_DOUBLE_EQ(r.success_rate, 0.5);
  EXPECT_EQ(r.groups.at("easy").successes, 1);
  EXPECT_EQ(r.groups.at("still").successes, 0);
  EXPECT_EQ(r.records[0].path.size(), 41u);
  // Re-planned every 4 steps with horizon min(remaining, 100): 40, 36, ..., 4.
  ASSERT_EQ(planner.horizons.size(), 10u);
  EXPECT_EQ(planner.horizons.front(), 40);
  EXPECT_EQ(planner.horizons.back(), 4);
  EXPECT_EQ(r.replan_ms.size(), 10u);
  const auto j = r.toJson();
  EXPECT_EQ(j["episode_results"].size(), 2u);
  EXPECT_TRUE(j["episode_results"][0]["success"].get<bool>());
  EXPECT_EQ(j["episode_results"][0]["group"], "easy");
  EXPECT_EQ(j["env"], "point_maze");
  EXPECT_EQ(j["method"], "pldm");
  EXPECT_TRUE(j.contains("replan_ms_per_env_median"));
}

TEST(MazeEval, TallyCountsGroupsFromTheRecordsAlone)
{
  eval::EvalReport r;
  EXPECT_NO_THROW(r.tally());  // no records: zeros, not a division by zero
  EXPECT_EQ(r.episodes, 0);
  EXPECT_DOUBLE_EQ(r.success_rate, 0.0);
  const std::vector<std::tuple<std::string, int, bool>> recs = {
      {"dmin_1", 1, true}, {"dmin_1", 1, false}, {"dmin_3", 3, true}, {"dmin_3", 5, true}, {"train", 0, false}};
  for (const auto& [group, dmin, success] : recs)
  {
    eval::EpisodeRecord rec;
    rec.group = group;
    rec.info["ood_distance"] = dmin;
    rec.success = success;
    r.records.push_back(rec);
  }
  r.successes = 99;  // stale values are recomputed, not added to
  r.groups["stale"].episodes = 7;
  r.tally();
  EXPECT_EQ(r.episodes, 5);
  EXPECT_EQ(r.successes, 3);
  EXPECT_DOUBLE_EQ(r.success_rate, 0.6);
  ASSERT_EQ(r.groups.size(), 3u);
  EXPECT_DOUBLE_EQ(r.groups.at("dmin_1").success_rate, 0.5);
  EXPECT_DOUBLE_EQ(r.groups.at("dmin_3").success_rate, 1.0);
  EXPECT_DOUBLE_EQ(r.groups.at("dmin_3").means.at("ood_distance"), 4.0);
  EXPECT_EQ(r.toJson()["groups"]["dmin_3"]["mean_ood_distance"].get<double>(), 4.0);
  EXPECT_EQ(r.groups.at("train").successes, 0);
}

TEST(MazeEval, TinyModelWithMppiPlansEveryTrialInOneBatch)
{
  auto model = tinyMazeModel();
  plan::MppiConfig pc;
  pc.num_samples = 16;
  pc.lambda = 0.0025;
  pc.max_horizon = 10;
  pc.max_step = 1.0;
  plan::MppiPlanner planner(model, data::Normalizer::identity(), pc);
  eval::MazeEvalConfig cfg;
  cfg.max_steps = 8;
  cfg.single_env_timing = 2;
  const auto r = eval::evaluateMaze(model, planner, corridorTrials(), cfg, pc.max_horizon, {}, {});
  EXPECT_EQ(r.replan_ms.size(), 2u);  // one call per re-plan for both environments
  EXPECT_EQ(r.single_env_replan_ms.size(), 2u);
  ASSERT_EQ(r.single_env_replan_cpu_ms.size(), 2u);
  EXPECT_GT(r.single_env_replan_cpu_ms[0], 0.0);
  for (const auto& rec : r.records)
  {
    ASSERT_EQ(rec.path.size(), 9u);
    for (const auto& p : rec.path)
      EXPECT_TRUE(std::isfinite(p[0]) && std::isfinite(p[1]));
  }
  // The agent moved under the planner's (random, untrained) actions: the loop applies them.
  EXPECT_NE(r.records[0].path.front(), r.records[0].path.back());
  EXPECT_THROW(eval::evaluateMaze(model, planner, {}, cfg, 10, {}, {}), std::invalid_argument);
}

TEST(MazeEval, EverySettingIsDeclaredOnceWithADocAndARange)
{
  const auto& rows = eval::MazeEvalConfig::params().all();
  EXPECT_EQ(rows.size(), 12u);
  for (const auto& r : rows)
  {
    EXPECT_FALSE(r.doc.empty()) << "eval." << r.name;
    EXPECT_EQ(r.why(r.def), "") << "eval." << r.name;
  }
  // A default-constructed config holds the table's defaults (the reference's protocol).
  const eval::MazeEvalConfig d;
  EXPECT_EQ(d.trials, "");
  EXPECT_EQ(d.trials_seed, -1);
  EXPECT_EQ(d.max_steps, 200);
  EXPECT_EQ(d.replan_every, 4);
  EXPECT_EQ(d.batch_envs, 200);
  EXPECT_EQ(d.record_paths, 1000);
  EXPECT_EQ(d.train_layouts, "train_5");
  EXPECT_EQ(d.success_distance, 0.0);

  // One JSON key per row, with its type.
  const auto j = d.toJson();
  EXPECT_EQ(j.size(), rows.size());
  for (const auto& r : rows)
    EXPECT_TRUE(j.contains(r.name)) << r.name;
  EXPECT_TRUE(j.at("trials_seed").is_number_integer());
  EXPECT_TRUE(j.at("max_steps").is_number_integer());
  EXPECT_TRUE(j.at("success_distance").is_number_float());
  EXPECT_TRUE(j.at("trials").is_string());

  // The path rows are resolved against the config's folder after the read; the other strings are kept as written.
  test::TempDir dir;
  std::ofstream(dir.file("t.yaml")) << "seed: 1\n";
  const auto c = eval::MazeEvalConfig::fromConfig(
      ConfigNode::loadString("{trials: t.yaml, layouts_dir: ., train_layouts: t, max_trials: 3}", "m.yaml"),
      dir.file(""));
  EXPECT_EQ(c.trials, dir.file("t.yaml"));
  EXPECT_EQ(c.train_layouts, "t");
  EXPECT_EQ(c.max_trials, 3);
  const auto back = eval::MazeEvalConfig::fromConfig(ConfigNode::loadString(c.toJson().dump(), "eval.json"), "");
  EXPECT_EQ(back.toJson(), c.toJson());

  // A value out of a row's range names the key; so does the check across two knobs.
  auto err = [](const std::string& yaml) {
    return errorOf([&] { eval::MazeEvalConfig::fromConfig(ConfigNode::loadString(yaml, "m.yaml").child("eval"), ""); });
  };
  EXPECT_NE(err("eval: {max_steps: 0}\n").find("eval.max_steps"), std::string::npos);
  EXPECT_NE(err("eval: {trials_seed: -2}\n").find("eval.trials_seed"), std::string::npos);
  EXPECT_NE(err("eval: {success_distance: 10.5}\n").find("eval.success_distance"), std::string::npos);
  EXPECT_NE(err("eval: {layout: 'OOO'}\n").find("eval.max_trials"), std::string::npos);
}

TEST(MazeTools, TrainThenEvaluateEndToEnd)
{
  test::TempDir dir;
  const std::string cfg = dir.file("train.yaml");
  std::ofstream(cfg) << tinyTrainYaml(2);
  auto r = test::run(test::bin("pldm_train") + " --config " + cfg + " --output " + dir.file("run"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const std::string ecfg = dir.file("eval.yaml");
  std::ofstream(ecfg) << "planner: {num_samples: 8, noise_sigma: 5.0, lambda: 0.0025, max_horizon: 12, max_step: 1.0}\n"
                      << "eval: {trials: " << test::source("config/point_maze/eval/heldout_40.yaml")
                      << ", max_trials: 3, max_steps: 8, replan_every: 4, batch_envs: 3, single_env_timing: 1}\n";
  // The same tool as for Two-Rooms: the environment and the method come from the checkpoint.
  r = test::run(test::bin("pldm_eval") + " --checkpoint " + dir.file("run/checkpoint.pt") + " --config " + ecfg +
                " --output " + dir.file("report.json"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  std::ifstream in(dir.file("report.json"));
  const auto j = nlohmann::json::parse(in);
  EXPECT_EQ(j["env"], "point_maze");
  EXPECT_EQ(j["method"], "pldm");
  EXPECT_EQ(j["episodes"].get<int>(), 3);
  EXPECT_EQ(j["trials_mode"], "heldout");
  EXPECT_EQ(j["threads"].get<int>(), 1);
  EXPECT_EQ(j["config"]["planner"]["num_samples"].get<int>(), 8);
  ASSERT_EQ(j["runs"].size(), 1u);
  const auto& run = j["runs"][0];
  EXPECT_EQ(run["episode_results"].size(), 3u);
  EXPECT_EQ(run["episode_results"][0]["group"], "heldout");
  EXPECT_TRUE(run["episode_results"][0].contains("layout"));
  EXPECT_EQ(run["replan_calls"].get<int>(), 2);
  EXPECT_EQ(run["single_env_replan_ms"].size(), 1u);
  EXPECT_TRUE(run["checkpoint_hash"].get<std::string>().rfind("fnv1a64:", 0) == 0);
  EXPECT_TRUE(run["trials_hash"].get<std::string>().rfind("fnv1a64:", 0) == 0);
  // The report plots (trajectories over the layouts, and success against D_min by group).
  r = test::run("/usr/bin/python3 " + test::source("scripts/pldm_plot.py") + " maze " + dir.file("report.json") +
                " --out " + dir.file("maze.png"));
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_GT(std::filesystem::file_size(dir.file("maze.png")), 1000u);
  // A held-out report has no D_min groups: the D_min plot says so instead of drawing an empty figure.
  r = test::run("/usr/bin/python3 " + test::source("scripts/pldm_plot.py") + " maze_dmin " + dir.file("report.json") +
                " --out " + dir.file("dmin.png"));
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.output.find("no train / dmin_N groups"), std::string::npos) << r.output;
  // A bad knob in the eval config is named, and so is a trials file that does not exist.
  std::ofstream(ecfg) << "planner: {num_samples: 8}\neval: {replan_evry: 4, max_trials: 1, trials: "
                      << test::source("config/point_maze/eval/heldout_40.yaml") << "}\n";
  r = test::run(test::bin("pldm_eval") + " --checkpoint " + dir.file("run/checkpoint.pt") + " --config " + ecfg +
                " --output " + dir.file("report2.json"));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find("replan_evry"), std::string::npos) << r.output;
  std::ofstream(ecfg) << "planner: {num_samples: 8}\neval: {trials: x.json}\n";
  r = test::run(test::bin("pldm_eval") + " --checkpoint " + dir.file("run/checkpoint.pt") + " --config " + ecfg +
                " --output " + dir.file("report2.json"));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find("x.json: no such trials file"), std::string::npos) << r.output;
}

}  // namespace
}  // namespace pldm
