#include "pldm/envs/point_maze/loader.h"

#include "pldm/data/loader_config.h"

#include <fmt/format.h>

#include <algorithm>
#include <cstring>
#include <limits>

namespace pldm
{
namespace data
{
MazeWindowLoader::MazeWindowLoader(std::shared_ptr<const MazeDataset> ds, const env::MazeCameraConfig& cam,
                                   const env::PointMazePhysics& physics, const LoaderConfig& cfg)
  : ds_(std::move(ds)), cfg_(cfg), renderer_(*ds_, cam, physics), side_(cam.out)
{
  if (cfg_.normalize)
    throw std::invalid_argument("MazeWindowLoader: loader.normalize must be false for the maze (the reference uses "
                                "the identity normaliser: raw pixels, velocities and actions)");
  if (cfg_.window < 2)
    throw std::invalid_argument(fmt::format("MazeWindowLoader: loader.window = {} must be >= 2", cfg_.window));
  if (cfg_.batch_size < 1)
    throw std::invalid_argument(fmt::format("MazeWindowLoader: loader.batch_size = {} must be >= 1", cfg_.batch_size));
  per_episode_ = static_cast<int64_t>(ds_->episode_length) + 1 - cfg_.window;
  if (per_episode_ <= 0)
    throw std::invalid_argument(fmt::format("MazeWindowLoader: loader.window = {} does not fit the dataset's episodes "
                                            "of {} frames (the last frame is never used, as in the reference)",
                                            cfg_.window, ds_->episode_length + 1));
  total_windows_ = per_episode_ * ds_->numEpisodes();
  if (total_windows_ > std::numeric_limits<uint32_t>::max())
    throw std::invalid_argument("MazeWindowLoader: more than 2^32 windows");
  if (cfg_.drop_last && total_windows_ < cfg_.batch_size)
    throw std::invalid_argument(fmt::format("MazeWindowLoader: {} windows are fewer than one batch of {} (drop_last)",
                                            total_windows_, cfg_.batch_size));
  startEpoch(0);
}

int64_t MazeWindowLoader::batchesPerEpoch() const
{
  return data::batchesPerEpoch(cfg_, total_windows_);
}

void MazeWindowLoader::startEpoch(int64_t epoch)
{
  epochOrder(cfg_, total_windows_, epoch, order_);
  cursor_ = 0;
}

void MazeWindowLoader::skipBatches(int64_t n)
{
  cursor_ = std::min<int64_t>(total_windows_, cursor_ + n * cfg_.batch_size);
}

bool MazeWindowLoader::next(MazeWindowBatch& out)
{
  std::vector<int64_t> ids;
  if (!data::nextBatchIds(cfg_, order_, total_windows_, cursor_, ids))
    return false;
  fill(ids, out);
  return true;
}

void MazeWindowLoader::fill(const std::vector<int64_t>& window_ids, MazeWindowBatch& out) const
{
  const int T = cfg_.window;
  const int b = static_cast<int>(window_ids.size());
  const int64_t frame = renderer_.frameBytes();
  out.batch = b;
  out.window = T;
  out.channels = 3;
  out.size = side_;
  // resize() keeps capacity, so steady-state batches never reallocate.
  out.images.resize(static_cast<size_t>(b) * T * frame);
  out.velocities.resize(static_cast<size_t>(b) * T * 2);
  out.positions.resize(static_cast<size_t>(b) * T * 2);
  out.actions.resize(static_cast<size_t>(b) * (T - 1) * 2);
  out.window_ids.resize(static_cast<size_t>(b));
  for (int i = 0; i < b; ++i)
  {
    const int64_t wid = window_ids[static_cast<size_t>(i)];
    if (wid < 0 || wid >= total_windows_)
      throw std::out_of_range(fmt::format("MazeWindowLoader: window id {} outside [0, {})", wid, total_windows_));
    out.window_ids[static_cast<size_t>(i)] = wid;
    const int64_t e = wid / per_episode_;
    const int off = static_cast<int>(wid % per_episode_);
    for (int t = 0; t < T; ++t)
    {
      const size_t bt = static_cast<size_t>(i) * T + t;
      const float* s = ds_->state(e, off + t);
      out.positions[bt * 2] = s[0];
      out.positions[bt * 2 + 1] = s[1];
      out.velocities[bt * 2] = s[2];
      out.velocities[bt * 2 + 1] = s[3];
      renderer_.render(e, off + t, out.images.data() + bt * static_cast<size_t>(frame));
      if (t + 1 < T)
      {
        const float* a = ds_->action(e, off + t);
        const size_t k = (static_cast<size_t>(i) * (T - 1) + t) * 2;
        out.actions[k] = a[0];
        out.actions[k + 1] = a[1];
      }
    }
  }
}

}  // namespace data
}  // namespace pldm
