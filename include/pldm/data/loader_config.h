#pragma once
/// @file loader_config.h
/// What every window loader shares: its settings (`loader:` of a training config) and how it orders an epoch, so
/// that an epoch's order depends only on the loader config and the epoch number (resume and the probe rely on it).

#include "pldm/common/config.h"
#include "pldm/common/params.h"

#include <cstdint>
#include <vector>

namespace pldm
{
namespace data
{
/// Loader settings (`loader:`). The knobs are declared once, in params() (loader_config.cpp).
struct LoaderConfig
{
  LoaderConfig() { params().defaults(*this); }
  int window;        ///< frames per sample (T); T-1 actions
  int batch_size;
  bool shuffle;
  bool drop_last;
  uint64_t seed;     ///< the epoch order's stream (up to int64 max)
  bool normalize;    ///< apply the Normalizer; otherwise states are raw 0..255 floats and actions raw px
  /// Data-parallel training: this process reads shard `shard_index` of `shard_count` of every batch. Not knobs: the
  /// trainer sets them from the process group, and they are in no config, report or sweep key.
  int shard_index = 0, shard_count = 1;

  static const Params<LoaderConfig>& params();
  static LoaderConfig fromConfig(const ConfigNode& node);
  /// Every knob; `seed` stays an unsigned JSON integer (checkpoints store this, sweeps hash it).
  nlohmann::json toJson() const;
};

/// Batches in an epoch of `windows` windows (the last partial batch counts unless `cfg.drop_last`).
int64_t batchesPerEpoch(const LoaderConfig& cfg, int64_t windows);

/// The window order of epoch `epoch`: 0..windows-1, shuffled by (cfg.seed, epoch) when `cfg.shuffle` is set.
void epochOrder(const LoaderConfig& cfg, int64_t windows, int64_t epoch, std::vector<uint32_t>& order);

/// The next batch of an epoch: up to batch_size window ids from `order` at `cursor` (of `windows` in all), which
/// advances past them; of those, shard cfg.shard_index's contiguous share. False at the epoch's end, or before a
/// short last batch when drop_last is set or it has fewer windows than there are shards.
bool nextBatchIds(const LoaderConfig& cfg, const std::vector<uint32_t>& order, int64_t windows, int64_t& cursor,
                  std::vector<int64_t>& ids);

}  // namespace data
}  // namespace pldm
