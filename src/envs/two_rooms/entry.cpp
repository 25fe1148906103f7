// Two-Rooms' registry entry: what the generic trainer, evaluator and controller take from this environment.

#include "pldm/envs/two_rooms/entry.h"

#include "pldm/common/config.h"
#include "pldm/envs/two_rooms/tasks.h"
#include "pldm/envs/two_rooms/eval.h"
#include "pldm/train/trainer.h"

#include <fmt/format.h>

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
  const auto cfg = eval::EvalConfig::fromConfig(node);
  protocol = cfg.protocol();
  resolved = {{"eval", cfg.toJson()}, {"eval_seed", cfg.seed}, {"geometry", env::trainedGeometry(config).toJson()}};
  return std::make_unique<TwoRoomsTasks>(env::trainedGeometry(config), cfg.tasks());
}
}  // namespace

EnvEntry twoRoomsEntry()
{
  EnvEntry e;
  e.name = "two_rooms";
  e.summary = "Two-Rooms: a point agent in two 65 x 65 px rooms joined by a door (2-d displacement actions)";
  e.check_training = checkTraining;
  e.data_source = makeTwoRoomsDataSource;
  e.io = makeIo;
  e.tasks = makeTasks;
  return e;
}

void registerTwoRooms()
{
  registry().add(twoRoomsEntry());
}

}  // namespace envs
}  // namespace pldm
