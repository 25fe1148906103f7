#pragma once
/// @file data_source.h
/// What the trainer needs from an environment's data: batches of T-frame windows as tensors, the normaliser, a
/// model-compatibility check and the facts an evaluator needs (stored in the checkpoint). One implementation per
/// environment, in its folder (src/envs/<name>/data_source.cpp), handed out by the registry (envs/registry.h), so
/// that trainer.cpp has no environment-specific branches.

#include "pldm/data/normalizer.h"
#include "pldm/model/world_model.h"

#include <nlohmann/json.hpp>
#include <torch/torch.h>

#include <functional>
#include <memory>
#include <string>
#include <vector>

namespace pldm
{
namespace train
{
struct TrainConfig;
struct CheckpointMeta;

/// One training batch, time-major (row t * B + b of `obs` is frame t of sample b), already on the device.
struct TrainBatch
{
  int window = 0, batch = 0;
  torch::Tensor obs;        ///< [T * B, C, H, W] float, normalised as the model expects
  torch::Tensor proprio;    ///< [T * B, P] or undefined (maze: the raw velocity)
  torch::Tensor actions;    ///< [T - 1, B, A] in model units
  torch::Tensor locations;  ///< [T, B, 2] true positions on the CPU (probe targets only; never a model input)
  int64_t step = 0;         ///< the optimisation step this batch is for (the trainer sets it)
};

/// Random access to the dataset's frames, for methods that draw their own samples (goal-conditioned RL: a state,
/// its successor and goals anywhere in its trajectory). Rows are numbered as the dataset stores them; within a
/// trajectory, row r's action leads to row r + 1, and the last row's action leads out of the stored data.
class FrameSource
{
public:
  virtual ~FrameSource() = default;
  /// The first row of each trajectory, then the row count.
  virtual const std::vector<int64_t>& trajectoryStarts() const = 0;
  /// The observations of `rows` as the model takes them: obs [n, C, H, W] (normalised as PLDM's, on `device`) and
  /// proprio [n, P] (undefined if the environment has none). A state-only environment fills proprio alone.
  virtual void frames(const std::vector<int64_t>& rows, const torch::Device& device, bool channels_last,
                      torch::Tensor& obs, torch::Tensor& proprio) = 0;
  /// The actions of `rows` in environment units, [n, A] on the CPU.
  virtual torch::Tensor actions(const std::vector<int64_t>& rows) const = 0;
  /// The observation's image channels and side (0 for a state-only environment) and proprio size.
  virtual int channels() const = 0;
  virtual int imageSize() const = 0;
  virtual int proprioDim() const = 0;
  virtual int actionDim() const = 0;
};


/// An environment's training data.
class TrainingDataSource
{
public:
  virtual ~TrainingDataSource() = default;
  /// The env name recorded in checkpoints ("two_rooms", "point_maze").
  virtual std::string env() const = 0;
  virtual int64_t batchesPerEpoch() const = 0;
  /// Starts epoch `epoch` (its order is a function of the loader seed and epoch alone).
  virtual void startEpoch(int64_t epoch) = 0;
  /// Skips `n` batches of the current epoch (exact resume).
  virtual void skipBatches(int64_t n) = 0;
  /// Fills `out` with the next batch of the epoch; returns false at its end.
  virtual bool next(TrainBatch& out, const torch::Device& device, bool channels_last) = 0;
  /// The statistics the model is trained with (stored in the checkpoint).
  virtual const data::Normalizer& normalizer() const = 0;
  /// Keys merged into the checkpoint's config for evaluators (Two-Rooms: "geometry"; maze: "maze").
  virtual nlohmann::json checkpointInfo() const = 0;
  /// Throws ConfigError naming the model knob if the architecture cannot take this data.
  virtual void checkModel(const model::ModelConfig& m) const = 0;
  /// Random access to single frames (FrameSource), or null if this environment's data has none.
  virtual FrameSource* frames() { return nullptr; }
};

/// Builds the data source of a training config; it may generate the dataset into `out_dir` (dataset.npz, reused on
/// the next run). `prior` is the checkpoint being resumed (its normaliser is kept), or null. EnvEntry::data_source.
using DataSourceFactory = std::function<std::unique_ptr<TrainingDataSource>(
    const TrainConfig& cfg, const std::string& out_dir, const CheckpointMeta* prior)>;

}  // namespace train
}  // namespace pldm
