#include "pldm/envs/two_rooms/loader.h"


#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <numeric>
#include <stdexcept>

namespace pldm
{
namespace data
{
Normalizer fitNormalizer(const TrajectoryDataset& ds, const env::TwoRoomsGeometry& g, int64_t sample_frames,
                         uint64_t seed)
{
  ds.validate("fitNormalizer");
  Normalizer n;
  n.action_mean.assign(2, 0.f);
  n.action_std.assign(2, 1.f);
  n.location_mean.assign(2, 0.f);
  n.location_std.assign(2, 1.f);
  n.state_mean.assign(2, 0.f);
  n.state_std.assign(2, 1.f);
  const int64_t rows = ds.rows();
  double s[4] = {0, 0, 0, 0}, q[4] = {0, 0, 0, 0};
  for (int64_t i = 0; i < rows; ++i)
  {
    const double v[4] = {ds.actions[2 * i], ds.actions[2 * i + 1], ds.locations[2 * i], ds.locations[2 * i + 1]};
    for (int k = 0; k < 4; ++k)
      s[k] += v[k], q[k] += v[k] * v[k];
  }
  // Unbiased estimates, like torch.std.
  auto stdev = [&](int k) {
    const double m = s[k] / rows;
    return rows > 1 ? std::sqrt(std::max(0.0, (q[k] - rows * m * m) / (rows - 1))) : 0.0;
  };
  for (int k = 0; k < 2; ++k)
  {
    n.action_mean[k] = static_cast<float>(s[k] / rows);
    n.action_std[k] = static_cast<float>(stdev(k));
    n.location_mean[k] = static_cast<float>(s[2 + k] / rows);
    n.location_std[k] = static_cast<float>(stdev(2 + k));
  }

  // Pixel statistics after min-max, over sampled frames.
  const int64_t plane = static_cast<int64_t>(g.img_size) * g.img_size;
  std::vector<uint8_t> obs(2 * static_cast<size_t>(plane));
  std::vector<float> mm(2 * static_cast<size_t>(plane));
  Normalizer raw;  // min-max only: mean 0, std 1
  raw.state_std = {1.f - 1e-6f, 1.f - 1e-6f};
  const std::vector<uint8_t> walls = env::renderWalls(g);
  std::memcpy(obs.data() + plane, walls.data(), static_cast<size_t>(plane));
  Rng rng = Rng::derive(seed, 77);
  double ps[2] = {0, 0}, pq[2] = {0, 0};
  const int64_t frames = std::max<int64_t>(1, sample_frames);
  for (int64_t f = 0; f < frames; ++f)
  {
    const int64_t r = rng.uniformInt(0, rows - 1);
    env::renderDot(g, Eigen::Vector2d(ds.locations[2 * r], ds.locations[2 * r + 1]), obs.data());
    raw.normalizeObservation(obs.data(), 2, plane, mm.data());
    for (int c = 0; c < 2; ++c)
    {
      const float* p = mm.data() + c * plane;
      for (int64_t i = 0; i < plane; ++i)
        ps[c] += p[i], pq[c] += static_cast<double>(p[i]) * p[i];
    }
  }
  const double cnt = static_cast<double>(frames) * plane;
  for (int c = 0; c < 2; ++c)
  {
    const double m = ps[c] / cnt;
    n.state_mean[c] = static_cast<float>(m);
    n.state_std[c] = static_cast<float>(std::sqrt(std::max(0.0, (pq[c] - cnt * m * m) / (cnt - 1))));
  }
  return n;
}


WindowLoader::WindowLoader(std::shared_ptr<const TrajectoryDataset> ds, const env::TwoRoomsGeometry& g,
                           const LoaderConfig& cfg, const Normalizer& normalizer)
  : ds_(std::move(ds)), geometry_(g), cfg_(cfg), normalizer_(cfg.normalize ? normalizer : Normalizer::identity())
{
  if (!ds_)
    throw std::invalid_argument("WindowLoader: null dataset");
  if (cfg_.window < 2 || cfg_.batch_size < 1)
    throw std::invalid_argument(fmt::format("WindowLoader: window ({}) must be >= 2 and batch_size ({}) >= 1",
                                            cfg_.window, cfg_.batch_size));
  window_starts_.reserve(static_cast<size_t>(ds_->numTrajectories()) + 1);
  window_starts_.push_back(0);
  for (int64_t t = 0; t < ds_->numTrajectories(); ++t)
    window_starts_.push_back(window_starts_.back() + std::max<int64_t>(0, ds_->length(t) - cfg_.window + 1));
  total_windows_ = window_starts_.back();
  if (total_windows_ == 0)
  {
    int64_t longest = 0;
    for (int64_t t = 0; t < ds_->numTrajectories(); ++t)
      longest = std::max(longest, ds_->length(t));
    throw std::invalid_argument(fmt::format("WindowLoader: no trajectory has {} frames (the longest has {}); lower the window",
                                            cfg_.window, longest));
  }
  if (total_windows_ > std::numeric_limits<uint32_t>::max())
    throw std::invalid_argument("WindowLoader: more than 2^32 windows");
  if (cfg_.drop_last && total_windows_ < cfg_.batch_size)
    throw std::invalid_argument(fmt::format("WindowLoader: {} windows are fewer than one batch of {} (drop_last)",
                                            total_windows_, cfg_.batch_size));
  const int64_t plane = static_cast<int64_t>(g.img_size) * g.img_size;
  std::vector<uint8_t> obs(2 * static_cast<size_t>(plane), 0);
  std::vector<float> norm(2 * static_cast<size_t>(plane));
  const std::vector<uint8_t> walls = env::renderWalls(g);
  std::memcpy(obs.data() + plane, walls.data(), static_cast<size_t>(plane));
  if (cfg_.normalize)
  {
    normalizer_.normalizeObservation(obs.data(), 2, plane, norm.data());
    wall_plane_.assign(norm.begin() + plane, norm.end());
  }
  else
  {
    wall_plane_.assign(obs.begin() + plane, obs.end());  // raw 0..255
  }
  startEpoch(0);
}


int64_t WindowLoader::batchesPerEpoch() const
{
  return data::batchesPerEpoch(cfg_, total_windows_);
}

void WindowLoader::startEpoch(int64_t epoch)
{
  epochOrder(cfg_, total_windows_, epoch, order_);
  cursor_ = 0;
}

void WindowLoader::locate(int64_t window_id, int64_t& traj, int64_t& offset) const
{
  const auto it = std::upper_bound(window_starts_.begin(), window_starts_.end(), window_id);
  traj = static_cast<int64_t>(it - window_starts_.begin()) - 1;
  offset = window_id - window_starts_[static_cast<size_t>(traj)];
}

void WindowLoader::prepare(WindowBatch& out, int batch) const
{
  const int T = cfg_.window;
  const int64_t plane = static_cast<int64_t>(geometry_.img_size) * geometry_.img_size;
  out.batch = batch;
  out.window = T;
  out.channels = 2;
  out.height = out.width = geometry_.img_size;
  // resize() keeps capacity, so steady-state batches never reallocate.
  out.states.resize(static_cast<size_t>(batch) * T * 2 * plane);
  out.actions.resize(static_cast<size_t>(batch) * (T - 1) * 2);
  out.locations.resize(static_cast<size_t>(batch) * T * 2);
  out.window_ids.resize(static_cast<size_t>(batch));
}

bool WindowLoader::next(WindowBatch& out)
{
  std::vector<int64_t> ids;
  if (!data::nextBatchIds(cfg_, order_, total_windows_, cursor_, ids))
    return false;
  fill(ids, out);
  return true;
}

void WindowLoader::fill(const std::vector<int64_t>& window_ids, WindowBatch& out) const
{
  const int T = cfg_.window;
  const int b = static_cast<int>(window_ids.size());
  prepare(out, b);
  const env::TwoRoomsGeometry& g = geometry_;
  const int n = g.img_size;
  const int64_t plane = static_cast<int64_t>(n) * n;
  const Normalizer& nz = normalizer_;
  std::vector<uint8_t> dot(static_cast<size_t>(plane));
  for (int i = 0; i < b; ++i)
  {
    const int64_t wid = window_ids[static_cast<size_t>(i)];
    if (wid < 0 || wid >= total_windows_)
      throw std::out_of_range(fmt::format("WindowLoader: window id {} outside [0, {})", wid, total_windows_));
    out.window_ids[static_cast<size_t>(i)] = wid;
    int64_t traj, off;
    locate(wid, traj, off);
    const int64_t row0 = ds_->starts[static_cast<size_t>(traj)] + off;
    for (int t = 0; t < T; ++t)
    {
      const int64_t r = row0 + t;
      const float x = ds_->locations[2 * r], y = ds_->locations[2 * r + 1];
      out.locations[(static_cast<size_t>(i) * T + t) * 2] = x;
      out.locations[(static_cast<size_t>(i) * T + t) * 2 + 1] = y;
      if (t + 1 < T)
        for (int k = 0; k < 2; ++k)
        {
          const float a = ds_->actions[2 * r + k];
          out.actions[(static_cast<size_t>(i) * (T - 1) + t) * 2 + k] = cfg_.normalize ? nz.normalizeAction(a, k) : a;
        }
      renderFrame(x, y, dot, out.states.data() + (static_cast<size_t>(i) * T + t) * 2 * plane);
    }
  }
}

void WindowLoader::renderFrame(float x, float y, std::vector<uint8_t>& dot, float* frame) const
{
  const env::TwoRoomsGeometry& g = geometry_;
  const int64_t plane = static_cast<int64_t>(g.img_size) * g.img_size;
  const Normalizer& nz = normalizer_;
  // The dot channel is zero outside a small window, so each frame is a constant fill plus a few writes.
  const float inv_std0 = 1.f / (nz.stateStd(0) + 1e-6f);
  env::renderDot(g, Eigen::Vector2d(x, y), dot.data());
  float lo = 0.f, scale = 1.f;
  if (nz.min_max)
  {
    const auto mm = std::minmax_element(dot.begin(), dot.end());
    lo = *mm.first;
    scale = 1.f / (static_cast<float>(*mm.second) - lo + 1e-6f);
  }
  if (cfg_.normalize)
    for (int64_t p = 0; p < plane; ++p)
      frame[p] = ((static_cast<float>(dot[static_cast<size_t>(p)]) - lo) * scale - nz.stateMean(0)) * inv_std0;
  else
    for (int64_t p = 0; p < plane; ++p)
      frame[p] = static_cast<float>(dot[static_cast<size_t>(p)]);
  std::memcpy(frame + plane, wall_plane_.data(), static_cast<size_t>(plane) * sizeof(float));
}

void WindowLoader::frames(const std::vector<int64_t>& rows, float* out) const
{
  const int64_t plane = static_cast<int64_t>(geometry_.img_size) * geometry_.img_size;
  std::vector<uint8_t> dot(static_cast<size_t>(plane));
  for (size_t i = 0; i < rows.size(); ++i)
  {
    const int64_t r = rows[i];
    if (r < 0 || r >= ds_->rows())
      throw std::out_of_range(fmt::format("WindowLoader: row {} outside [0, {})", r, ds_->rows()));
    renderFrame(ds_->locations[2 * r], ds_->locations[2 * r + 1], dot, out + static_cast<int64_t>(i) * 2 * plane);
  }
}

}  // namespace data
}  // namespace pldm
