#pragma once
/// @file dataset.h
/// An offline Ant U-Maze dataset in OGBench's flat layout (ogbench/utils.py load_dataset), so an OGBench loader reads
/// it as is: per episode of L transitions, L + 1 rows (s_0, a_0) ... (s_L, a_L), `terminals` 1 on the last row only;
/// the last row's action was taken but its outcome is not stored, as in OGBench. Members: observations (N, 29) f32,
/// actions (N, 8) f32, terminals (N,) f32, qpos (N, 15) f32 and qvel (N, 14) f32 (the pre-step physics state, the
/// same numbers as the observation; optional), metadata (JSON string). N = episodes x (L + 1). docs/envs/ant_umaze.md.

#include <nlohmann/json.hpp>

#include <cstdint>
#include <string>
#include <vector>

namespace pldm
{
namespace data
{
constexpr int kAntDatasetFormatVersion = 1;

struct AntDataset
{
  int trajectory_length = 500;      ///< L: transitions per episode; L + 1 rows
  std::vector<float> observations;  ///< E x (L+1) x 29
  std::vector<float> actions;       ///< E x (L+1) x 8
  nlohmann::json metadata = nlohmann::json::object();

  int64_t rowsPerEpisode() const { return trajectory_length + 1; }
  int64_t numEpisodes() const;
  int64_t numTransitions() const { return numEpisodes() * trajectory_length; }
  const float* state(int64_t e, int t) const { return &observations[(e * rowsPerEpisode() + t) * 29]; }
  const float* action(int64_t e, int t) const { return &actions[(e * rowsPerEpisode() + t) * 8]; }
  /// Throws DataError (prefixed by `what`) on inconsistent sizes or non-finite values.
  void validate(const std::string& what) const;
};

/// Writes `ds` atomically; `store_physics` adds qpos and qvel (OGBench's locomotion sets carry them).
void saveAntDataset(const std::string& path, const AntDataset& ds, bool store_physics = true);
/// Reads an Ant dataset written by saveAntDataset, or any OGBench-layout file with equal-length episodes; throws
/// DataError naming the file and the problem.
AntDataset loadAntDataset(const std::string& path);

/// What a dataset covers (docs/envs/ant_umaze.md, "Dataset diagnostics").
struct AntDatasetStats
{
  int64_t episodes = 0, transitions = 0;
  std::vector<std::vector<int64_t>> cell_visits;  ///< rows x cols of the 5 x 5 maze: states per cell
  double mean_displacement_10 = 0.0;              ///< mean ||xy(t + 10) - xy(t)|| (m)
  double corner_crossing_fraction = 0.0;          ///< episodes that visit the U's corner cell (2, 3)
  double healthy_fraction = 0.0;                  ///< states with the torso height in [0.2, 1.0]
  nlohmann::json toJson() const;
};
AntDatasetStats antDatasetStats(const AntDataset& ds);

}  // namespace data
}  // namespace pldm
