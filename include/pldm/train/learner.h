#pragma once
/// @file learner.h
/// The seam between the generic trainer and a method's training: the trainer owns the data, the learning-rate
/// schedule, logging, the checkpoint cadence, resume and interruption; a Learner owns its networks and optimisers
/// and does one optimisation step per batch. PLDM (JEPA world model) is one implementation; a goal-conditioned
/// policy is another. A method hands its learner out through its registry entry (methods/registry.h).

#include "pldm/train/checkpoint.h"
#include "pldm/train/data_source.h"
#include "pldm/train/distributed.h"

#include <torch/torch.h>

#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace pldm
{
namespace train
{
/// Loss terms of one step, in the order the logs and losses.csv show them.
using LossTerms = std::vector<std::pair<std::string, torch::Tensor>>;

class Learner
{
public:
  virtual ~Learner() = default;
  /// The method's registry name, recorded in its checkpoints.
  virtual std::string method() const = 0;
  /// True when the learner draws its own samples through TrainingDataSource::frames(): the trainer then passes
  /// batches holding only `step`, and never reads a window (goal-conditioned RL).
  virtual bool drawsOwnSamples() const { return false; }
  /// One optimisation step on `batch` with every optimiser at learning rate `lr`. Returns the loss terms as scalar
  /// tensors, "total" among them (the trainer averages them over its logging window).
  virtual LossTerms step(const TrainBatch& batch, double lr) = 0;
  /// A representation-health figure logged beside the losses (PLDM: the mean per-dimension std of the last
  /// batch's first-frame latents; a collapse warning fires below run.collapse_std). None if the method has none.
  virtual std::optional<double> embeddingStd() { return std::nullopt; }
  /// Writes weights, optimiser state and `meta` to `path` atomically.
  virtual void save(const std::string& path, const CheckpointMeta& meta) = 0;
  /// Restores weights and optimiser state from a checkpoint this learner's method wrote (for --resume); returns its
  /// metadata. Throws CheckpointError when the checkpoint's architecture differs from the config's.
  virtual CheckpointMeta restore(const std::string& path) = 0;
  /// Data-parallel training (docs/scale.md): called once, after construction and any restore, before the first step,
  /// when this process is rank `rank` of `world`. The learner broadcasts its parameters and buffers through `sync`
  /// (every replica starts as rank 0's) and, in every step, calls sync.average() once, between backward and the
  /// optimiser step. The trainer's batches then hold this rank's share; a learner drawing its own samples draws its
  /// share itself. The default refuses: a method must opt in.
  virtual void attach(GradientSync& sync, int rank, int world)
  {
    throw DistributedError("method " + method() + " has no data-parallel training");
  }
  /// After the last step of an uninterrupted run: whatever the method trains or writes once (PLDM: the position
  /// probe into out_dir/probe.pt and probe.json).
  virtual void finish(TrainingDataSource& data, const std::string& out_dir) {}
};

}  // namespace train
}  // namespace pldm
