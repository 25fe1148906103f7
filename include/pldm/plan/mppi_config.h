#pragma once
/// @file mppi_config.h
/// MPPI's settings, torch-free so that the controller's header (and the ROS node) need not include libtorch.

#include "pldm/common/config.h"
#include "pldm/common/params.h"

#include <nlohmann/json.hpp>

#include <cstdint>
#include <string>
#include <vector>

namespace pldm
{
namespace plan
{
/// The default objective (costs.h): a goal term and an avoid term, both of weight 1 (only one is active at a time).
std::vector<nlohmann::json> defaultCosts();

/// MPPI settings (`planner:`). Defaults are the paper's Two-Rooms values; the reference YAML uses 12 / 2000. The
/// knobs are declared once, in params() (planner.cpp); `costs` is the objective as a list (costs.h).
struct MppiConfig
{
  MppiConfig() { params().defaults(*this); }
  int num_samples;
  double noise_sigma;        ///< a VARIANCE (std = sqrt), in normalised action units, as in the reference
  double lambda;             ///< temperature
  double noise_correlation;  ///< AR(1) correlation of the sampling noise over the horizon; 0 = white
  int iterations;
  int max_horizon;
  double min_step, max_step;  ///< action-norm bounds, in normalised action units
  int init_random_rows;
  std::string warm_start;     ///< reference, shift or none
  uint64_t seed;
  /// The objective, resolved (CostTerm::toJson form): each entry has `type`, `weight` and its type's settings.
  std::vector<nlohmann::json> costs = defaultCosts();

  static const Params<MppiConfig>& params();
  /// Reads `planner:`; a bad value or a knob from an older release throws ConfigError naming it.
  static MppiConfig fromConfig(const ConfigNode& node);
  nlohmann::json toJson() const;
  /// Empty if every knob is valid, else the first problem, by name.
  std::string check() const;
};

}  // namespace plan
}  // namespace pldm
