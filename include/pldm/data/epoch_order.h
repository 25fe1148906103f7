#pragma once
/// @file epoch_order.h
/// How every window loader orders an epoch, so that an epoch's order depends only on the loader config and the
/// epoch number (resume and the probe rely on it).

#include "pldm/data/window_loader.h"

#include <cstdint>
#include <vector>

namespace pldm
{
namespace data
{
/// Batches in an epoch of `windows` windows (the last partial batch counts unless `cfg.drop_last`).
int64_t batchesPerEpoch(const LoaderConfig& cfg, int64_t windows);

/// The window order of epoch `epoch`: 0..windows-1, shuffled by (cfg.seed, epoch) when `cfg.shuffle` is set.
void epochOrder(const LoaderConfig& cfg, int64_t windows, int64_t epoch, std::vector<uint32_t>& order);

}  // namespace data
}  // namespace pldm
