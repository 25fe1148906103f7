// Two-Rooms' registry entry: what the generic trainer, evaluator and controller take from this environment.

#include "pldm/envs/two_rooms/entry.h"

#include "pldm/common/config.h"
#include "pldm/envs/two_rooms/chase.h"
#include "pldm/envs/two_rooms/dataset_stats.h"
#include "pldm/envs/two_rooms/generator.h"
#include "pldm/envs/two_rooms/tasks.h"
#include "pldm/envs/two_rooms/eval.h"
#include "pldm/train/trainer.h"

#include <fmt/format.h>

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
  if (c.model.encoder != "impala" && c.model.encoder != "fast_cnn")
    root.child("model").fail("encoder", fmt::format("= {} is not a Two-Rooms encoder (impala or fast_cnn)",
                                                    c.model.encoder));
}

std::shared_ptr<const plan::MpcEnv> makeIo(const nlohmann::json& config, const data::Normalizer& normalizer,
                                           const plan::MpcUnits& units)
{
  return std::make_shared<TwoRoomsMpcEnv>(env::trainedGeometry(config), normalizer, units);
}

std::unique_ptr<env::TaskSuite> makeTasks(const ConfigNode& node, const std::string&, const nlohmann::json& config,
                                          env::EvalProtocol& protocol, nlohmann::json& resolved)
{
  if (node.getEnum("task", "reach", {"reach", "chase"}) == "chase")
  {
    const auto chase = ChaseConfig::fromConfig(node);
    protocol = chase.protocol();
    resolved = {{"eval", chase.toJson()}, {"eval_seed", chase.seed},
                {"geometry", env::trainedGeometry(config).toJson()}};
    return std::make_unique<ChaseTasks>(env::trainedGeometry(config), chase);
  }
  const auto cfg = eval::EvalConfig::fromConfig(node);
  protocol = cfg.protocol();
  resolved = {{"eval", cfg.toJson()}, {"eval_seed", cfg.seed}, {"geometry", env::trainedGeometry(config).toJson()}};
  return std::make_unique<TwoRoomsTasks>(env::trainedGeometry(config), cfg.tasks());
}

/// The dataset config of a request, with its overrides.
data::TwoRoomsDatasetConfig datasetConfig(const GenerateRequest& r)
{
  auto cfg = data::TwoRoomsDatasetConfig::fromConfig(*r.config);
  r.config->checkNoUnknownKeys();
  if (r.store_images)
    throw std::invalid_argument("two_rooms datasets hold positions only (frames are drawn on load): "
                                "--store-images does not apply");
  if (r.seed >= 0)
    cfg.seed = static_cast<uint64_t>(r.seed);
  if (r.transitions > 0)
    cfg.transitions = r.transitions;
  return cfg;
}

/// pldm_generate: the dataset, then its statistics (door crossings, coverage) as the summary.
nlohmann::json generate(const GenerateRequest& r)
{
  const auto cfg = datasetConfig(r);
  if (r.log)
    r.log(fmt::format("{}: {} trajectories x {} rows (episode_length {}), seed {} -> {}", cfg.name,
                      cfg.numTrajectories(), cfg.rowsPerTrajectory(), cfg.episode_length, cfg.seed, r.output));
  data::TrajectoryDataset ds = data::generateTwoRoomsDataset(cfg, r.progress);
  ds.metadata["config_file"] = r.config_file;
  data::saveDataset(r.output, ds);
  return data::computeStats(ds, cfg.geometry).toJson();
}
}  // namespace

void registerTwoRooms()
{
  EnvEntry e;
  e.name = "two_rooms";
  e.summary = "Two-Rooms: a point agent in two 65 x 65 px rooms joined by a door (2-d displacement actions)";
  e.check_training = checkTraining;
  e.data_source = makeTwoRoomsDataSource;
  e.io = makeIo;
  e.tasks = makeTasks;
  e.generate = generate;
  e.dataset_config = [](const GenerateRequest& r) { return datasetConfig(r).toJson(); };
  e.generate_unit = "trajectories";
  registry().add(std::move(e));
}

}  // namespace envs
}  // namespace pldm
