#pragma once
/// @file checkpoint.h
/// World-model checkpoints: weights, optimizer state, step, the fully resolved config, the normaliser and a
/// format version in one file, written atomically, and validated on load (a truncated or corrupt file, another
/// format version, or a different architecture each fail with a message that names the problem).

#include "pldm/common/error.h"
#include "pldm/data/normalizer.h"
#include "pldm/model/losses.h"
#include "pldm/model/world_model.h"

#include <nlohmann/json.hpp>
#include <torch/torch.h>

#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace pldm
{
namespace train
{
/// Any problem reading or writing a checkpoint.
using CheckpointError = Error<struct CheckpointErrorTag>;

constexpr int kCheckpointFormatVersion = 1;

/// Everything about a checkpoint except its tensors.
struct CheckpointMeta
{
  int format_version = kCheckpointFormatVersion;
  int64_t step = 0;             ///< optimizer steps done
  int64_t total_steps = 0;      ///< steps the run will do
  nlohmann::json config;        ///< fully resolved training config (model, loss, optim, data, ...)
  data::Normalizer normalizer;  ///< statistics the model was trained with
  nlohmann::json losses;        ///< last logged loss terms
  std::string env = "two_rooms";  ///< the registered environment it was trained on (envs/registry.h)
  std::string method = "pldm";    ///< the registered method that wrote it (methods/registry.h)
  std::string weights_checksum;  ///< FNV-1a of every weight, checked on load
};

/// What a method's checkpoint holds besides its metadata: named modules (parameters and buffers) and named
/// optimisers. The weights checksum covers the modules marked `checked` (a method's networks; not, say, PLDM's
/// IDM head, which only training uses).
struct CheckpointParts
{
  struct Module
  {
    std::string name;
    torch::nn::Module* module = nullptr;
    bool checked = true;
    bool optional = false;  ///< absent from a checkpoint: left as it is (loading)
  };
  std::vector<Module> modules;
  std::vector<std::pair<std::string, torch::optim::Optimizer*>> optimizers;
};

/// Writes `path` atomically (temporary sibling, fsync, rename): the format version, `meta` and every part.
void saveCheckpoint(const std::string& path, const CheckpointParts& parts, const CheckpointMeta& meta);

/// Reads every module of `parts` (each tensor's name and shape checked, then the checksum) and, with
/// `optimizers`, every optimiser (a checkpoint without one cannot be resumed). Returns the metadata.
CheckpointMeta loadCheckpoint(const std::string& path, const CheckpointParts& parts, bool optimizers);

/// A world model's checkpoint (PLDM): the parts "model" (checked), "loss" and "optimizer". `loss` and `optimizer`
/// may be null (e.g. exported models).
void saveCheckpoint(const std::string& path, model::WorldModel& model, model::JepaLoss* loss,
                    torch::optim::Optimizer* optimizer, const CheckpointMeta& meta);

/// Reads only the metadata (validates the file and its format version).
CheckpointMeta readCheckpointMeta(const std::string& path);

/// A model restored from a checkpoint.
struct LoadedModel
{
  model::WorldModel model{nullptr};
  CheckpointMeta meta;
};

/// Builds the checkpoint's architecture and loads its weights, verifying every tensor's shape and the
/// weights' checksum.
LoadedModel loadModel(const std::string& path);

/// Restores weights, IDM head and optimizer state into existing objects (for --resume). Throws CheckpointError if
/// `expected_model` differs from the checkpoint's architecture, naming the differing keys.
CheckpointMeta restoreTraining(const std::string& path, const model::ModelConfig& expected_model,
                               model::WorldModel& model, model::JepaLoss& loss, torch::optim::Optimizer& optimizer);

/// Keys whose values differ between two JSON objects (dotted paths), for error messages.
std::vector<std::string> jsonDifferences(const nlohmann::json& a, const nlohmann::json& b, const std::string& prefix = "");

}  // namespace train
}  // namespace pldm
