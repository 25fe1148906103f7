#include "pldm/envs/ant_umaze/dataset.h"

#include "pldm/data/npz.h"
#include "pldm/envs/ant_umaze/model.h"

#include <fmt/format.h>

#include <cmath>

namespace pldm
{
namespace data
{
namespace
{
constexpr int64_t kObs = env::kAntStateDim, kAct = env::kAntNu;
}

int64_t AntDataset::numEpisodes() const
{
  return static_cast<int64_t>(observations.size()) / (rowsPerEpisode() * kObs);
}

void AntDataset::validate(const std::string& what) const
{
  auto bad = [&](const std::string& m) { throw DataError(fmt::format("{}: {}", what, m)); };
  if (trajectory_length < 1)
    bad(fmt::format("trajectory_length = {} must be >= 1", trajectory_length));
  const int64_t E = numEpisodes();
  if (E == 0)
    bad("no episodes");
  if (static_cast<int64_t>(observations.size()) != E * rowsPerEpisode() * kObs)
    bad(fmt::format("observations hold {} floats, not a whole number of {}-row episodes of 29", observations.size(),
                    rowsPerEpisode()));
  if (static_cast<int64_t>(actions.size()) != E * rowsPerEpisode() * kAct)
    bad(fmt::format("actions hold {} floats, expected {} episodes x {} rows x 8", actions.size(), E, rowsPerEpisode()));
  for (float v : observations)
    if (!std::isfinite(v))
      bad("non-finite observation");
  for (float v : actions)
    if (!std::isfinite(v) || std::abs(v) > 1.0f)
      bad("an action is non-finite or outside [-1, 1]");
}

void saveAntDataset(const std::string& path, const AntDataset& ds, bool store_physics)
{
  ds.validate("saveAntDataset(" + path + ")");
  const int64_t E = ds.numEpisodes(), R = ds.rowsPerEpisode(), N = E * R;
  nlohmann::json meta = ds.metadata;
  meta["env"] = "ant_umaze";
  meta["format_version"] = kAntDatasetFormatVersion;
  meta["trajectory_length"] = ds.trajectory_length;
  meta["episodes"] = E;
  std::vector<float> terminals(static_cast<size_t>(N), 0.0f);
  for (int64_t e = 0; e < E; ++e)
    terminals[static_cast<size_t>((e + 1) * R - 1)] = 1.0f;
  std::vector<std::pair<std::string, NpyArray>> arrays;
  arrays.emplace_back("observations", NpyArray::fromFloat(ds.observations, {N, kObs}));
  arrays.emplace_back("actions", NpyArray::fromFloat(ds.actions, {N, kAct}));
  arrays.emplace_back("terminals", NpyArray::fromFloat(terminals, {N}));
  if (store_physics)
  {
    std::vector<float> qpos(static_cast<size_t>(N * env::kAntNq)), qvel(static_cast<size_t>(N * env::kAntNv));
    for (int64_t r = 0; r < N; ++r)
    {
      const float* s = &ds.observations[static_cast<size_t>(r * kObs)];
      std::copy_n(s, env::kAntNq, &qpos[static_cast<size_t>(r * env::kAntNq)]);
      std::copy_n(s + env::kAntNq, env::kAntNv, &qvel[static_cast<size_t>(r * env::kAntNv)]);
    }
    arrays.emplace_back("qpos", NpyArray::fromFloat(qpos, {N, env::kAntNq}));
    arrays.emplace_back("qvel", NpyArray::fromFloat(qvel, {N, env::kAntNv}));
  }
  arrays.emplace_back("metadata", NpyArray::fromString(meta.dump()));
  writeNpz(path, arrays);
}

AntDataset loadAntDataset(const std::string& path)
{
  NpzReader r(path);
  for (const char* k : {"observations", "actions", "terminals"})
    if (!r.has(k))
      throw DataError(fmt::format("{}: not an Ant dataset (member '{}' is missing)", path, k));
  AntDataset ds;
  if (r.has("metadata"))
  {
    try
    {
      ds.metadata = nlohmann::json::parse(r.read("metadata").toString());
    }
    catch (const nlohmann::json::exception& e)
    {
      throw DataError(fmt::format("{}: bad metadata: {}", path, e.what()));
    }
    if (ds.metadata.value("env", "ant_umaze") != "ant_umaze")
      throw DataError(fmt::format("{}: metadata env is '{}', not ant_umaze", path, ds.metadata.value("env", "")));
  }
  const NpyArray obs = r.read("observations"), act = r.read("actions");
  const std::vector<float> term = r.read("terminals").toFloat();
  if (obs.shape.size() != 2 || obs.shape[1] != kObs)
    throw DataError(fmt::format("{}: observations must be (N, 29)", path));
  const int64_t N = obs.shape[0];
  if (act.shape.size() != 2 || act.shape[0] != N || act.shape[1] != kAct)
    throw DataError(fmt::format("{}: actions must be (N, 8) with N = {}", path, N));
  if (static_cast<int64_t>(term.size()) != N || N == 0 || term.back() != 1.0f)
    throw DataError(fmt::format("{}: terminals must be (N,) with the last row 1", path));
  // Episodes end where terminals is 1; pldm's loader takes equal lengths (one trajectory_length per file).
  int64_t rows = 0;
  while (term[static_cast<size_t>(rows)] != 1.0f)
    ++rows;
  ++rows;
  if (rows < 2 || N % rows != 0)
    throw DataError(fmt::format("{}: the first episode has {} rows; episodes need at least 2 and one common length",
                                path, rows));
  for (int64_t k = 0; k < N; ++k)
    if ((term[static_cast<size_t>(k)] == 1.0f) != ((k + 1) % rows == 0))
      throw DataError(fmt::format("{}: episodes of different lengths (the first has {} rows; row {} breaks it)", path,
                                  rows, k));
  ds.trajectory_length = static_cast<int>(rows - 1);
  ds.observations = obs.toFloat();
  ds.actions = act.toFloat();
  ds.validate(path);
  return ds;
}

// ------------------------------------------------------------------------------------------------------------
nlohmann::json AntDatasetStats::toJson() const
{
  return {{"episodes", episodes},
          {"transitions", transitions},
          {"cell_visits", cell_visits},
          {"mean_displacement_10_steps", mean_displacement_10},
          {"corner_crossing_fraction", corner_crossing_fraction},
          {"healthy_fraction", healthy_fraction}};
}

AntDatasetStats antDatasetStats(const AntDataset& ds)
{
  const auto maze = env::AntMaze::uMaze();
  AntDatasetStats st;
  st.episodes = ds.numEpisodes();
  st.transitions = ds.numTransitions();
  st.cell_visits.assign(static_cast<size_t>(maze.rows()), std::vector<int64_t>(static_cast<size_t>(maze.cols()), 0));
  double disp = 0.0;
  int64_t disp_n = 0, healthy = 0, crossing = 0;
  const int R = static_cast<int>(ds.rowsPerEpisode());
  for (int64_t e = 0; e < st.episodes; ++e)
  {
    bool corner = false;
    for (int t = 0; t < R; ++t)
    {
      const float* s = ds.state(e, t);
      const auto [i, j] = env::AntMaze::cellOf(s[0], s[1]);
      if (i >= 0 && j >= 0 && i < maze.rows() && j < maze.cols())
        ++st.cell_visits[static_cast<size_t>(i)][static_cast<size_t>(j)];
      corner = corner || (i == 2 && j == 3);
      healthy += s[2] >= env::kAntHealthyZMin && s[2] <= env::kAntHealthyZMax ? 1 : 0;
      if (t + 10 < R)
      {
        const float* s10 = ds.state(e, t + 10);
        disp += std::hypot(s10[0] - s[0], s10[1] - s[1]);
        ++disp_n;
      }
    }
    crossing += corner ? 1 : 0;
  }
  st.mean_displacement_10 = disp_n ? disp / static_cast<double>(disp_n) : 0.0;
  st.corner_crossing_fraction = static_cast<double>(crossing) / static_cast<double>(std::max<int64_t>(1, st.episodes));
  st.healthy_fraction = static_cast<double>(healthy) / static_cast<double>(std::max<int64_t>(1, st.episodes * R));
  return st;
}

}  // namespace data
}  // namespace pldm
