#pragma once
/// @file two_rooms_eval.h
/// The paper's Two-Rooms MPC evaluation (pldm_reference.md section 1.8): N seeded episodes of a level, at most
/// `max_steps` steps each, re-planning every `replan_every` steps; an episode succeeds if at any step the agent is
/// within `success_distance` px of the goal. Every environment of the evaluation is batched into one planner call.
/// Ground truth (positions) is used here only to score episodes; the planner sees encoded observations.

#include "pldm/common/config.h"
#include "pldm/data/window_loader.h"
#include "pldm/env/two_rooms.h"
#include "pldm/model/world_model.h"
#include "pldm/plan/planner.h"

#include <nlohmann/json.hpp>
#include <torch/torch.h>

#include <array>
#include <functional>
#include <string>
#include <vector>

namespace pldm
{
namespace eval
{
/// Evaluation protocol (`eval:`). Defaults are the paper's.
struct EvalConfig
{
  int episodes = 100;
  int max_steps = 200;
  int replan_every = 1;
  std::string level = "medium";      ///< medium (opposite rooms) or easy
  int easy_span_steps = 16;
  uint64_t seed = 42;
  double success_distance = 1.41421356237;  ///< mean((p - g)^2) < 1, i.e. distance < sqrt(2) px
  int batch_envs = 100;              ///< environments planned together (memory grows with it)
  int record_paths = 8;              ///< episodes whose paths go into the report
  /// Stop planning for an episode once it has succeeded. The success rate and steps to success are unchanged
  /// (success is decided at the first step within the distance); the final distance is then the one at which the
  /// episode stopped. The reference runs all max_steps steps (false).
  bool stop_on_success = false;

  static EvalConfig fromConfig(const ConfigNode& node);
  nlohmann::json toJson() const;
};

/// A trained position probe (latent -> x, y in pixels), as saved by the trainer beside its checkpoint.
class LocationProbe
{
public:
  /// Loads probe.pt; throws std::runtime_error naming the file on any problem.
  explicit LocationProbe(const std::string& path);
  /// [N, D] latents -> [N, 2] pixel positions.
  torch::Tensor predict(const torch::Tensor& latents) const;

private:
  mutable torch::nn::Sequential net_{nullptr};  // forward() is non-const in libtorch
  torch::Tensor mean_, std_;
};

/// One episode's outcome.
struct EpisodeRecord
{
  std::array<double, 2> start{}, goal{};
  bool success = false;
  int steps_to_success = -1;  ///< first step within the success distance, -1 if never
  double min_distance = 0.0, final_distance = 0.0;
  std::vector<std::array<float, 2>> path;          ///< true positions (recorded episodes only)
  std::vector<std::array<float, 2>> planned_path;  ///< the first plan through the probe (recorded episodes only)
};

/// The evaluation's results.
struct EvalReport
{
  double success_rate = 0.0;
  int episodes = 0, successes = 0;
  double mean_steps_to_success = 0.0;
  std::vector<double> replan_ms;  ///< latency of each planner call (encode + plan) for a batch of `batch_envs`
  std::vector<double> replan_ms_per_env;  ///< each call's latency divided by the environments it planned
  std::vector<double> encode_ms;
  double replan_ms_median = 0.0, replan_ms_p95 = 0.0;
  double episode_seconds_mean = 0.0;  ///< wall time per episode (batch wall time / environments)
  int threads = 0;
  std::vector<EpisodeRecord> records;

  nlohmann::json toJson(bool with_paths = true) const;
};

/// The q-quantile (0..1) of `v` with linear interpolation; 0 for an empty vector.
double percentile(std::vector<double> v, double q);

/// Encodes rendered uint8 observations [N, 2, H, W] with the reference normalisation.
torch::Tensor encodeObservations(model::WorldModel& model, const data::Normalizer& normalizer, const uint8_t* obs,
                                 int n, int img_size, bool channels_last = true);

/// Runs the evaluation. `probe` may be null (no planned paths). `progress(done, total)` counts decided episodes
/// (succeeded, or their batch finished) and is called after every environment step.
EvalReport evaluateTwoRooms(model::WorldModel model, const data::Normalizer& normalizer,
                            const env::TwoRoomsGeometry& geometry, const plan::MppiConfig& planner_config,
                            const EvalConfig& config, const LocationProbe* probe,
                            const std::function<void(int, int)>& progress = nullptr);

}  // namespace eval
}  // namespace pldm
