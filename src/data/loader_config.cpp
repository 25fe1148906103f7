#include "pldm/data/loader_config.h"

#include "pldm/common/rng.h"

#include <fmt/format.h>

#include <algorithm>
#include <limits>
#include <numeric>

namespace pldm
{
namespace data
{
const Params<LoaderConfig>& LoaderConfig::params()
{
  using C = LoaderConfig;
  static const auto table =
      Params<C>()
          .add("window", &C::window, 16, 2, 10000, "frames per sample (T); T-1 actions")
          .add("batch_size", &C::batch_size, 64, 1, 65536, "windows per batch")
          .add("shuffle", &C::shuffle, true, "shuffle the window order every epoch, by (seed, epoch)")
          .add("drop_last", &C::drop_last, true, "skip an epoch's last, partial batch")
          .add("seed", &C::seed, 0, 0, std::numeric_limits<int64_t>::max(), "the epoch order's random stream")
          .add("normalize", &C::normalize, true,
               "apply the Normalizer; otherwise states are raw 0..255 floats and actions raw px");
  return table;
}

LoaderConfig LoaderConfig::fromConfig(const ConfigNode& node)
{
  return params().make(node);
}

nlohmann::json LoaderConfig::toJson() const
{
  return params().toJson(*this);  // the seed stays unsigned (an unsigned member)
}

namespace
{
/// Whether an epoch's last, partial batch of `rest` windows is trained: not with drop_last, and not when it is too
/// small to give every data-parallel shard a window.
bool keepsPartial(const LoaderConfig& cfg, int64_t rest)
{
  return rest > 0 && !cfg.drop_last && rest >= cfg.shard_count;
}
}  // namespace

int64_t batchesPerEpoch(const LoaderConfig& cfg, int64_t windows)
{
  return windows / cfg.batch_size + (keepsPartial(cfg, windows % cfg.batch_size) ? 1 : 0);
}

void epochOrder(const LoaderConfig& cfg, int64_t windows, int64_t epoch, std::vector<uint32_t>& order)
{
  order.resize(static_cast<size_t>(windows));
  std::iota(order.begin(), order.end(), 0u);
  if (cfg.shuffle)
  {
    Rng rng = Rng::derive(cfg.seed, static_cast<uint64_t>(epoch));
    rng.shuffle(order.begin(), order.end());
  }
}

bool nextBatchIds(const LoaderConfig& cfg, const std::vector<uint32_t>& order, int64_t windows, int64_t& cursor,
                  std::vector<int64_t>& ids)
{
  const int64_t remaining = windows - cursor;
  if (remaining <= 0 || (remaining < cfg.batch_size && !keepsPartial(cfg, remaining)))
    return false;
  const int64_t b = std::min<int64_t>(cfg.batch_size, remaining);
  // This shard's contiguous share of the global batch (all of it with one shard).
  const int64_t lo = b * cfg.shard_index / cfg.shard_count, hi = b * (cfg.shard_index + 1) / cfg.shard_count;
  ids.assign(order.begin() + cursor + lo, order.begin() + cursor + hi);
  cursor += b;
  return true;
}

}  // namespace data
}  // namespace pldm
