#pragma once
/// @file dataset.h
/// An offline Diverse-PointMaze dataset (docs/reference_implementation.md section 5.4): per episode L actions and L + 1 states
/// (qpos_x, qpos_y, qvel_x, qvel_y) on one of the dataset's layouts. Images are optional: paper-scale sets store only
/// states and are re-rendered deterministically (FastMazeRenderer, microseconds per frame) when loaded, because
/// 1.01M frames of 3x64x64 uint8 would be 12.4 GB; small CPU-scale sets may store them (CHW uint8).
/// File: `.npz` with observations (E, L+1, 4) f32, actions (E, L, 2) f32, map_idx (E) i64, metadata (JSON string:
/// layout keys, physics, camera, generator config), and optionally images (E, L+1, 3, 64, 64) u8.

#include "pldm/data/npz.h"

#include <nlohmann/json.hpp>

#include <cstdint>
#include <string>
#include <vector>

namespace pldm
{
namespace data
{
/// Episodes stored episode-major.
struct MazeDataset
{
  int episode_length = 100;              ///< actions per episode (L); L + 1 states
  std::vector<float> observations;       ///< E x (L+1) x 4
  std::vector<float> actions;            ///< E x L x 2
  std::vector<int64_t> map_idx;          ///< E: index into `layouts`
  std::vector<std::string> layouts;      ///< layout keys
  std::vector<uint8_t> images;           ///< empty, or E x (L+1) x 3 x H x W
  int image_size = 64;                   ///< H = W of stored images
  nlohmann::json metadata = nlohmann::json::object();

  int64_t numEpisodes() const { return static_cast<int64_t>(map_idx.size()); }
  int64_t numTransitions() const { return numEpisodes() * episode_length; }
  int64_t frameBytes() const { return 3LL * image_size * image_size; }
  const float* state(int64_t e, int t) const { return &observations[(e * (episode_length + 1) + t) * 4]; }
  const float* action(int64_t e, int t) const { return &actions[(e * episode_length + t) * 2]; }
  /// Throws DataError (prefixed by `what`) on inconsistent sizes, non-finite values, bad map indices or layouts.
  void validate(const std::string& what) const;
};

constexpr int kMazeDatasetFormatVersion = 1;

/// Writes `ds` atomically.
void saveMazeDataset(const std::string& path, const MazeDataset& ds);
/// Reads a maze dataset; `load_images = false` skips a stored `images` member (bounded memory).
MazeDataset loadMazeDataset(const std::string& path, bool load_images = true);

}  // namespace data
}  // namespace pldm
