#include "pldm/data/loader_config.h"

#include "pldm/common/rng.h"

#include <fmt/format.h>

#include <algorithm>
#include <numeric>

namespace pldm
{
namespace data
{
LoaderConfig LoaderConfig::fromConfig(const ConfigNode& node)
{
  LoaderConfig c;
  c.window = static_cast<int>(node.getInt("window", c.window, 2, 10000));
  c.batch_size = static_cast<int>(node.getInt("batch_size", c.batch_size, 1, 65536));
  c.shuffle = node.getBool("shuffle", c.shuffle);
  c.drop_last = node.getBool("drop_last", c.drop_last);
  c.seed = static_cast<uint64_t>(node.getInt("seed", 0, 0, std::numeric_limits<int64_t>::max()));
  c.normalize = node.getBool("normalize", c.normalize);
  return c;
}

int64_t batchesPerEpoch(const LoaderConfig& cfg, int64_t windows)
{
  return cfg.drop_last ? windows / cfg.batch_size : (windows + cfg.batch_size - 1) / cfg.batch_size;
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

}  // namespace data
}  // namespace pldm
