#pragma once
/// @file loader_config.h
/// What every window loader shares: its settings (`loader:` of a training config) and how it orders an epoch, so
/// that an epoch's order depends only on the loader config and the epoch number (resume and the probe rely on it).

#include "pldm/common/config.h"

#include <cstdint>
#include <vector>

namespace pldm
{
namespace data
{
/// Loader settings.
struct LoaderConfig
{
  int window = 16;        ///< frames per sample (T); T-1 actions
  int batch_size = 64;
  bool shuffle = true;
  bool drop_last = true;
  uint64_t seed = 0;
  bool normalize = true;  ///< apply the Normalizer; otherwise states are raw 0..255 floats and actions raw px

  static LoaderConfig fromConfig(const ConfigNode& node);
};

/// Batches in an epoch of `windows` windows (the last partial batch counts unless `cfg.drop_last`).
int64_t batchesPerEpoch(const LoaderConfig& cfg, int64_t windows);

/// The window order of epoch `epoch`: 0..windows-1, shuffled by (cfg.seed, epoch) when `cfg.shuffle` is set.
void epochOrder(const LoaderConfig& cfg, int64_t windows, int64_t epoch, std::vector<uint32_t>& order);

}  // namespace data
}  // namespace pldm
