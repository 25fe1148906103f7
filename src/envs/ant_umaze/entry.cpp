// Ant U-Maze's registry entry: what the generic generator, trainer, evaluator and controller take from this
// environment (docs/envs/ant_umaze.md).

#include "pldm/common/config.h"
#include "pldm/common/hash.h"
#include "pldm/env/task_suite.h"
#include "pldm/envs/ant_umaze/entry.h"
#include "pldm/envs/ant_umaze/generator.h"
#include "pldm/envs/registry.h"
#include "pldm/plan/mpc_env.h"
#include "pldm/train/trainer.h"

#include <fmt/format.h>

#include <stdexcept>

namespace pldm
{
namespace envs
{
namespace
{
/// The dataset config of a request, with its overrides, checked again after them.
data::AntDatasetConfig datasetConfig(const GenerateRequest& r)
{
  auto cfg = data::AntDatasetConfig::fromConfig(*r.config, r.base_dir);
  r.config->checkNoUnknownKeys();
  if (r.seed >= 0)
    cfg.seed = static_cast<uint64_t>(r.seed);
  if (r.transitions > 0)
    cfg.transitions = r.transitions;
  if (r.store_images)
    throw std::invalid_argument("ant_umaze has no images to store (its observation is the 29-d state)");
  if (const auto why = data::AntDatasetConfig::params().check(cfg); !why.empty())
    throw ConfigError(fmt::format("{} (with command-line overrides): {}", r.config_file, why));
  return cfg;
}

nlohmann::json generate(const GenerateRequest& r)
{
  const auto cfg = datasetConfig(r);
  const auto expert = env::DirectionalExpert::load(cfg.expert);
  if (r.log)
    r.log(fmt::format("{}: {} episodes x {} transitions (noise {}, a new direction every {} steps), seed {}, expert "
                      "{} -> {}",
                      cfg.name, cfg.episodes(), cfg.trajectory_length, cfg.noise, cfg.direction_every, cfg.seed,
                      cfg.expert, r.output));
  auto ds = data::generateAntDataset(cfg, expert, r.progress);
  ds.metadata["config_file"] = r.config_file;
  ds.metadata["expert_hash"] = fileHash(cfg.expert);
  data::saveAntDataset(r.output, ds, cfg.store_physics);
  const auto stats = data::antDatasetStats(ds);
  nlohmann::json j = stats.toJson();
  j.erase("cell_visits");
  j["cell_visits"] = stats.cell_visits;
  return j;
}

void checkTraining(const train::TrainConfig& c, const ConfigNode& root)
{
  if (c.model.encoder != "ant_mlp")
    root.child("model").fail("encoder", fmt::format("= {}: the Ant's observation is its 29-d state (use ant_mlp)",
                                                    c.model.encoder));
  if (c.loader.normalize)
    root.child("loader").fail("normalize", "= true: the Ant trains on the raw state; set it to false");
}

/// The maze a checkpoint was trained in (its data source records it), else the U-maze.
env::AntMaze mazeOf(const nlohmann::json& config)
{
  if (config.is_object() && config.contains("ant_umaze") && config.at("ant_umaze").contains("maze"))
    return env::AntMaze::fromRows(config.at("ant_umaze").at("maze").get<std::vector<std::string>>());
  return env::AntMaze::uMaze();
}

std::unique_ptr<env::TaskSuite> makeTasks(const ConfigNode& node, const std::string&, const nlohmann::json& config,
                                          env::EvalProtocol& protocol, nlohmann::json& resolved)
{
  const auto cfg = AntEvalConfig::fromConfig(node);
  protocol = cfg.protocol();
  resolved = {{"eval", cfg.toJson()}};
  if (config.is_object() && config.contains("ant_umaze"))
    resolved["training_dataset"] = config.at("ant_umaze");
  return std::make_unique<AntTasks>(cfg);
}
}  // namespace

void registerAntUMaze()
{
  EnvEntry e;
  e.name = "ant_umaze";
  e.summary = "Ant U-Maze: OGBench's 8-motor ant in D4RL's U-maze (MuJoCo 2.2), 29-d state, 8 efforts";
  e.check_training = checkTraining;
  e.data_source = makeAntDataSource;
  e.io = [](const nlohmann::json& config, const data::Normalizer&, const plan::MpcUnits&) {
    return std::make_shared<AntMpcEnv>(mazeOf(config));
  };
  e.tasks = makeTasks;
  e.generate = generate;
  e.dataset_config = [](const GenerateRequest& r) { return datasetConfig(r).toJson(); };
  e.generate_unit = "episodes";
  registry().add(std::move(e));
}

}  // namespace envs
}  // namespace pldm
