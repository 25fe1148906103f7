#pragma once
/// @file dataset.h
/// An offline dataset of trajectories in the reference's flat NPZ layout (docs/reference_implementation.md section 2.1):
/// rows are (location_t, action_t) pairs, `terminals` marks each trajectory's last row, and images are not
/// stored: they are rendered from `locations` on load. Row t's action leads to row t+1's location; the action of a
/// trajectory's last row leads to a state that is not stored (the reference drops the final generated state).

#include "pldm/data/npz.h"

#include <nlohmann/json.hpp>

#include <cstdint>
#include <string>
#include <vector>

namespace pldm
{
namespace data
{
/// Trajectories stored row-major and concatenated.
struct TrajectoryDataset
{
  /// The environment whose trajectories this format holds (what a training config's `env` must name).
  static constexpr const char* kEnv = "two_rooms";
  std::vector<float> locations;  ///< rows x 2, pixels
  std::vector<float> actions;    ///< rows x 2, pixels per step
  std::vector<int64_t> starts{0};  ///< first row of each trajectory, then the total row count
  nlohmann::json metadata = nlohmann::json::object();  ///< generator config, seed, format version

  int64_t rows() const { return starts.back(); }
  int64_t numTrajectories() const { return static_cast<int64_t>(starts.size()) - 1; }
  int64_t length(int64_t traj) const { return starts[traj + 1] - starts[traj]; }
  /// Appends one trajectory of `len` rows (`loc` and `act` hold len*2 floats each).
  void append(const float* loc, const float* act, int64_t len);
  /// Appends every trajectory of `other` (metadata is kept from *this).
  void appendAll(const TrajectoryDataset& other);
  /// A dataset holding the given trajectories of *this, in that order.
  TrajectoryDataset select(const std::vector<int64_t>& trajectories) const;
  /// Throws DataError (prefixed by `what`) if shapes disagree, values are non-finite, or it is empty.
  void validate(const std::string& what) const;
};

/// Format version written into `metadata["format_version"]`.
constexpr int kDatasetFormatVersion = 1;

/// Writes `ds` as `.npz` (keys locations, actions, terminals, metadata) atomically.
void saveDataset(const std::string& path, const TrajectoryDataset& ds);
/// Reads an `.npz` in the reference layout (any numeric dtypes; an `observations` member, if present, is never
/// read, so location-only and rendered reference files both load in bounded memory).
TrajectoryDataset loadDataset(const std::string& path);

}  // namespace data
}  // namespace pldm
