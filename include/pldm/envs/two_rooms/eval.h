#pragma once
/// @file eval.h
/// The paper's Two-Rooms MPC evaluation of a PLDM checkpoint (docs/reference_implementation.md section 1.8): N seeded episodes
/// of a level, at most `max_steps` steps each, re-planning every `replan_every` steps; an episode succeeds if at any
/// step the agent is within `success_distance` px of the goal. Runs the one evaluator (evaluator.h) with the
/// Two-Rooms tasks and the PLDM agent.

#include "pldm/common/config.h"
#include "pldm/common/params.h"
#include "pldm/data/normalizer.h"
#include "pldm/envs/two_rooms/env.h"
#include "pldm/envs/two_rooms/tasks.h"
#include "pldm/eval/evaluator.h"
#include "pldm/eval/report.h"
#include "pldm/model/world_model.h"
#include "pldm/plan/planner.h"
#include "pldm/train/probe.h"

#include <nlohmann/json.hpp>
#include <torch/torch.h>

#include <functional>
#include <string>

namespace pldm
{
namespace eval
{
/// Evaluation protocol (`eval:`). Defaults are the paper's. The knobs are declared once, in params() (eval.cpp).
struct EvalConfig
{
  EvalConfig() { params().defaults(*this); }
  int episodes;
  int max_steps;
  int replan_every;
  std::string level;         ///< medium (opposite rooms) or easy
  int easy_span_steps;
  uint64_t seed;             ///< up to int64 max
  double success_distance;   ///< mean((p - g)^2) < 1, i.e. distance < sqrt(2) px
  int batch_envs;            ///< environments planned together (memory grows with it)
  int record_paths;          ///< episodes whose paths go into the report
  /// Stop planning for an episode once it has succeeded. The success rate and steps to success are unchanged
  /// (success is decided at the first step within the distance); the final distance is then the one at which the
  /// episode stopped. The reference runs all max_steps steps (false).
  bool stop_on_success;

  static const Params<EvalConfig>& params();
  static EvalConfig fromConfig(const ConfigNode& node);
  /// Every knob; `seed` stays an unsigned JSON integer (reports store this).
  nlohmann::json toJson() const;
  envs::TwoRoomsTaskConfig tasks() const;
  EvalProtocol protocol() const;
};

/// Encodes rendered uint8 observations [N, 2, H, W] with the reference normalisation.
torch::Tensor encodeObservations(model::WorldModel& model, const data::Normalizer& normalizer, const uint8_t* obs,
                                 int n, int img_size, bool channels_last = true);

/// Runs the evaluation. `probe` may be null (no planned paths). `progress(done, total)` counts decided episodes
/// (succeeded, or their batch finished) and is called after every environment step.
EvalReport evaluateTwoRooms(model::WorldModel model, const data::Normalizer& normalizer,
                            const env::TwoRoomsGeometry& geometry, const plan::MppiConfig& planner_config,
                            const EvalConfig& config, const train::LocationProbe* probe,
                            const std::function<void(int, int)>& progress = nullptr);

}  // namespace eval
}  // namespace pldm
