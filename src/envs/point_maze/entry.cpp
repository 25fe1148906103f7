// Diverse PointMaze's registry entry: what the generic trainer, evaluator and controller take from this environment.

#include "pldm/envs/point_maze/entry.h"

#include "pldm/common/config.h"
#include "pldm/envs/point_maze/trials.h"
#include "pldm/envs/point_maze/env.h"
#include "pldm/envs/point_maze/tasks.h"
#include "pldm/envs/point_maze/eval.h"
#include "pldm/envs/point_maze/generator.h"
#include "pldm/envs/point_maze/oracle.h"
#include "pldm/train/trainer.h"

#include <fmt/format.h>

#include <cmath>

#include <stdexcept>
#include <utility>

namespace pldm
{
namespace envs
{
namespace
{
void checkTraining(const train::TrainConfig& c, const ConfigNode& root)
{
  if (c.model.encoder != "menet6" && c.model.encoder != "maze_cnn" && c.model.encoder != "maze_spatial" &&
      c.model.encoder != "maze_glimpse")
    root.child("model").fail("encoder", fmt::format("= {} is not a PointMaze encoder (menet6, maze_cnn, maze_spatial "
                                                    "or maze_glimpse)", c.model.encoder));
  if (c.loader.normalize)
    root.child("loader").fail("normalize", "= true: the maze uses the identity normaliser "
                                           "(docs/reference_implementation.md section 9.13); set it to false");
}

/// The checkpoint's `maze` section (camera and physics), which every maze checkpoint records. A run with no model
/// (null config: the simulator planner) gets d4rl's physics and the default camera.
nlohmann::json mazeSection(const nlohmann::json& config)
{
  if (config.is_null())
    return {{"camera", env::MazeCameraConfig().toJson()}, {"physics", env::PointMazePhysics().toJson()}};
  if (!config.contains("maze") || !config.at("maze").contains("physics"))
    throw std::runtime_error("a point_maze checkpoint without config.maze.physics");
  return config.at("maze");
}

std::shared_ptr<const plan::MpcEnv> makeIo(const nlohmann::json& config, const data::Normalizer&,
                                           const plan::MpcUnits&)
{
  const auto mz = mazeSection(config);
  const int out = mz.contains("camera") ? mz.at("camera").value("out", 64) : 64;
  return std::make_shared<PointMazeMpcEnv>(out, mz.at("physics").value("success_distance", 0.5));
}

std::unique_ptr<env::TaskSuite> makeTasks(const ConfigNode& node, const std::string& base_dir,
                                          const nlohmann::json& config, env::EvalProtocol& protocol,
                                          nlohmann::json& resolved)
{
  const auto cfg = eval::MazeEvalConfig::fromConfig(node, base_dir);
  if (cfg.trials.empty() && cfg.layout.empty())
    node.fail("trials", "is empty: name a trials JSON or a trial config (or pass --trials), or set layout");
  const auto mz = mazeSection(config);
  const auto camera = env::MazeCameraConfig::fromJson(mz.at("camera"));
  const auto physics = cfg.physics(env::PointMazePhysics::fromJson(mz.at("physics")));
  const auto set = cfg.trialSet();
  protocol = cfg.protocol();
  resolved = {{"eval", cfg.toJson()},
              {"trials_source", set.source},
              {"trials_mode", set.mode},
              {"trials_seed", set.seed},
              {"training_layouts", mz.value("layouts", nlohmann::json::array())},
              {"training_dataset", {{"name", mz.value("dataset", "")}, {"transitions", mz.value("transitions", 0)}}}};
  return std::make_unique<PointMazeTasks>(set.trials, physics, camera);
}

/// The dataset config of a request, with its overrides, checked again after them.
data::MazeDatasetConfig datasetConfig(const GenerateRequest& r)
{
  auto cfg = data::MazeDatasetConfig::fromConfig(*r.config, r.base_dir);
  r.config->checkNoUnknownKeys();
  if (r.seed >= 0)
    cfg.seed = static_cast<uint64_t>(r.seed);
  if (r.transitions > 0)
    cfg.transitions = r.transitions;
  if (r.store_images)
    cfg.store_images = true;
  cfg.validate(r.config_file + " (with command-line overrides)");
  return cfg;
}

/// pldm_generate: the dataset (states and actions; frames if asked), then its mean speed and action size.
nlohmann::json generate(const GenerateRequest& r)
{
  const auto cfg = datasetConfig(r);
  if (r.log)
    r.log(fmt::format("{}: {} layouts x {} episodes x {} steps, seed {}, images {} -> {}", cfg.name,
                      cfg.layouts.size(), cfg.episodesPerLayout(), cfg.episode_length, cfg.seed,
                      cfg.store_images ? env::toString(cfg.backend) : "not stored", r.output));
  data::MazeDataset ds = data::generateMazeDataset(cfg, r.progress);
  ds.metadata["config_file"] = r.config_file;
  data::saveMazeDataset(r.output, ds);
  double speed = 0.0, act = 0.0;
  for (int64_t e = 0; e < ds.numEpisodes(); ++e)
    for (int t = 0; t < ds.episode_length; ++t)
    {
      const float* s = ds.state(e, t + 1);
      const float* a = ds.action(e, t);
      speed += std::hypot(s[2], s[3]);
      act += std::hypot(a[0], a[1]);
    }
  return {{"episodes", ds.numEpisodes()},
          {"transitions", ds.numTransitions()},
          {"layouts", ds.layouts.size()},
          {"images_stored", !ds.images.empty()},
          {"mean_speed", speed / ds.numTransitions()},
          {"mean_action_norm", act / ds.numTransitions()}};
}

/// The planner through the true simulator on the maze's trials: the eval config's `planner:` and `oracle:`.
std::unique_ptr<agent::Agent> simulatorAgent(const SimulatorRequest& r, env::EvalProtocol& protocol,
                                             nlohmann::json& resolved)
{
  const auto* tasks = dynamic_cast<const PointMazeTasks*>(r.tasks);
  if (!tasks)
    throw std::invalid_argument("point_maze simulator planner: the tasks are not PointMaze trials");
  const auto planner = plan::MppiConfig::fromConfig(r.config->child("planner"));
  const auto oracle = eval::MazeOracleConfig::fromConfig(r.config->child("oracle"));
  eval::applyOracleProtocol(oracle, protocol);
  resolved["oracle"] = oracle.toJson();
  return eval::makeMazeOracleAgent(tasks->trials(), planner, oracle, tasks->physics(), r.replan_every, r.threads);
}
}  // namespace

void registerPointMaze()
{
  EnvEntry e;
  e.name = "point_maze";
  e.summary = "Diverse PointMaze: d4rl's point mass in 6 x 6 mazes of many layouts (MuJoCo 2.2, 2-d force actions)";
  e.check_training = checkTraining;
  e.data_source = makePointMazeDataSource;
  e.io = makeIo;
  e.tasks = makeTasks;
  e.generate = generate;
  e.dataset_config = [](const GenerateRequest& r) { return datasetConfig(r).toJson(); };
  e.generate_unit = "episodes";
  e.simulator_agent = simulatorAgent;
  registry().add(std::move(e));
}

}  // namespace envs
}  // namespace pldm
