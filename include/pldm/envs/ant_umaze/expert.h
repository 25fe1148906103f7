#pragma once
/// @file expert.h
/// The Ant's directional expert (docs/envs/ant_umaze.md): a SAC policy that walks the ant along a commanded unit
/// direction z, trained on OGBench's online-ant-xy task (DirectionalAnt), then used noisily by the data collector.
/// OGBench's own expert weights cannot be fetched, so pldm trains its own with the same task and SAC settings and
/// ships the result (config/ant_umaze/expert/).

#include "pldm/methods/sac/sac.h"

#include <Eigen/Core>
#include <nlohmann/json.hpp>
#include <torch/torch.h>

#include <atomic>
#include <functional>
#include <memory>
#include <string>

namespace pldm
{
namespace env
{
/// A training run of the expert.
struct ExpertTrainOptions
{
  methods::SacConfig sac;
  uint64_t seed = 0;
  int64_t checkpoint_every = 10000;  ///< environment steps between checkpoints (checkpoint.pt, atomic)
  int64_t log_every = 5000;          ///< environment steps between progress lines (train.csv)
  int64_t eval_every = 50000;        ///< environment steps between quick noise-free speed checks
  std::string output;                ///< the run's folder
  bool resume = false;               ///< continue from <output>/checkpoint.pt
};

/// One progress line.
struct ExpertProgress
{
  int64_t step = 0, total = 0, episodes = 0;
  double recent_return = 0.0;   ///< mean return of the last 20 finished episodes
  double steps_per_second = 0.0;
  double eval_speed = 0.0;      ///< the latest quick check's noise-free speed along z (m/s); NaN before the first
  methods::SacLosses losses;
};

struct ExpertTrainResult
{
  int64_t steps = 0;
  bool interrupted = false;
  std::string expert;  ///< <output>/expert.pt, written when training reached its last step
  double seconds = 0.0;
};

/// Trains (or resumes) the expert; `stop` (may be null) ends the run after a checkpoint. Throws std::runtime_error
/// when a resumed run's config differs from the checkpoint's.
ExpertTrainResult trainDirectionalExpert(const ExpertTrainOptions& opts, const std::atomic<bool>* stop,
                                         const std::function<void(const ExpertProgress&)>& progress);

/// Writes the actor of a training run's checkpoint.pt as an expert.pt (a snapshot of a run in progress, for
/// checking it); throws std::runtime_error naming the file when it is not such a checkpoint.
void exportExpert(const std::string& checkpoint, const std::string& expert);

/// A trained expert: the SAC actor's mode, tanh(mean), on the 29-d input state[2:29] ++ z.
class DirectionalExpert
{
public:
  /// An expert over a trained actor (shared, not copied).
  DirectionalExpert(const methods::SacConfig& cfg, methods::TanhGaussianActor actor);
  /// Loads an expert.pt; throws std::runtime_error naming the file when it is not one.
  static DirectionalExpert load(const std::string& path);
  /// Writes the actor of a trained agent (expert.pt: the actor and its SAC config).
  static void save(const std::string& path, const methods::SacAgent& agent);

  /// Mode actions for a batch of inputs, [n, 29] -> [n, 8] in [-1, 1].
  torch::Tensor act(const torch::Tensor& inputs) const;
  const methods::SacConfig& config() const { return cfg_; }
  std::vector<torch::Tensor> actorParameters() const { return actor_->parameters(); }

private:
  methods::SacConfig cfg_;
  mutable methods::TanhGaussianActor actor_{nullptr};  // inference does not change it
};

/// The expert's acceptance checks on the floor-only task, over `episodes` ants with a held random direction for
/// `steps` steps each: the mean and the worst speed along z with no noise; the mean speed along z with Gaussian
/// action noise `noise` (clipped to [-1, 1], the data collector's protocol); the fraction of steps with a healthy
/// torso in each case.
struct ExpertCheck
{
  int episodes = 0, steps = 0;
  double noise = 0.0;
  double clean_speed = 0.0, clean_speed_min = 0.0, clean_healthy = 0.0;
  double noisy_speed = 0.0, noisy_healthy = 0.0;
  nlohmann::json toJson() const;
};
ExpertCheck checkExpert(const DirectionalExpert& expert, int episodes, int steps, double noise, uint64_t seed);

}  // namespace env
}  // namespace pldm
