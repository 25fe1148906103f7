// Diverse PointMaze's registry entry: what the generic trainer, evaluator and controller take from this environment.

#include "pldm/envs/point_maze/entry.h"

#include "pldm/common/config.h"
#include "pldm/envs/point_maze/trials.h"
#include "pldm/envs/point_maze/env.h"
#include "pldm/envs/point_maze/tasks.h"
#include "pldm/envs/point_maze/eval.h"
#include "pldm/train/trainer.h"

#include <fmt/format.h>

#include <stdexcept>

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

/// The checkpoint's `maze` section (camera and physics), which every maze checkpoint records.
const nlohmann::json& mazeSection(const nlohmann::json& config)
{
  if (!config.contains("maze") || !config.at("maze").contains("physics"))
    throw std::runtime_error("a point_maze checkpoint without config.maze.physics");
  return config.at("maze");
}

std::shared_ptr<const plan::MpcEnv> makeIo(const nlohmann::json& config, const data::Normalizer&,
                                           const plan::MpcUnits&)
{
  const auto& mz = mazeSection(config);
  const int out = mz.contains("camera") ? mz.at("camera").value("out", 64) : 64;
  return std::make_shared<PointMazeMpcEnv>(out, mz.at("physics").value("success_distance", 0.5));
}

std::unique_ptr<env::TaskSuite> makeTasks(const ConfigNode& node, const std::string& base_dir,
                                          const nlohmann::json& config, env::EvalProtocol& protocol,
                                          nlohmann::json& resolved)
{
  const auto cfg = eval::MazeEvalConfig::fromConfig(node, base_dir);
  if (cfg.trials.empty())
    node.fail("trials", "is empty: name a trials JSON or a trial config (or pass --trials)");
  const auto& mz = mazeSection(config);
  const auto camera = env::MazeCameraConfig::fromJson(mz.at("camera"));
  const auto physics = env::PointMazePhysics::fromJson(mz.at("physics"));
  const auto set = env::loadTrialSet(cfg.trials, cfg.trials_seed);
  protocol = cfg.protocol();
  resolved = {{"eval", cfg.toJson()},
              {"trials_source", set.source},
              {"trials_mode", set.mode},
              {"trials_seed", set.seed},
              {"training_layouts", mz.value("layouts", nlohmann::json::array())},
              {"training_dataset", {{"name", mz.value("dataset", "")}, {"transitions", mz.value("transitions", 0)}}}};
  return std::make_unique<PointMazeTasks>(set.trials, physics, camera);
}
}  // namespace

EnvEntry pointMazeEntry()
{
  EnvEntry e;
  e.name = "point_maze";
  e.summary = "Diverse PointMaze: d4rl's point mass in 6 x 6 mazes of many layouts (MuJoCo 2.2, 2-d force actions)";
  e.check_training = checkTraining;
  e.data_source = makePointMazeDataSource;
  e.io = makeIo;
  e.tasks = makeTasks;
  return e;
}

void registerPointMaze()
{
  registry().add(pointMazeEntry());
}

}  // namespace envs
}  // namespace pldm
