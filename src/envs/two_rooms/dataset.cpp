#include "pldm/envs/two_rooms/dataset.h"

#include <fmt/format.h>

#include <cmath>

namespace pldm
{
namespace data
{
void TrajectoryDataset::append(const float* loc, const float* act, int64_t len)
{
  locations.insert(locations.end(), loc, loc + 2 * len);
  actions.insert(actions.end(), act, act + 2 * len);
  starts.push_back(starts.back() + len);
}

void TrajectoryDataset::appendAll(const TrajectoryDataset& other)
{
  for (int64_t t = 0; t < other.numTrajectories(); ++t)
    append(other.locations.data() + 2 * other.starts[t], other.actions.data() + 2 * other.starts[t], other.length(t));
}

TrajectoryDataset TrajectoryDataset::select(const std::vector<int64_t>& trajectories) const
{
  TrajectoryDataset out;
  out.metadata = metadata;
  for (int64_t t : trajectories)
    out.append(locations.data() + 2 * starts[t], actions.data() + 2 * starts[t], length(t));
  return out;
}

void TrajectoryDataset::validate(const std::string& what) const
{
  if (numTrajectories() <= 0 || rows() <= 0)
    throw DataError(fmt::format("{}: the dataset is empty (no trajectories)", what));
  if (static_cast<int64_t>(locations.size()) != 2 * rows() || static_cast<int64_t>(actions.size()) != 2 * rows())
    throw DataError(fmt::format("{}: locations ({}) and actions ({}) must both hold 2 x {} rows", what,
                                locations.size(), actions.size(), rows()));
  for (int64_t i = 0; i < 2 * rows(); ++i)
  {
    if (!std::isfinite(actions[i]))
      throw DataError(fmt::format("{}: actions row {} is not finite ({})", what, i / 2, actions[i]));
    if (!std::isfinite(locations[i]))
      throw DataError(fmt::format("{}: locations row {} is not finite ({})", what, i / 2, locations[i]));
  }
}

void saveDataset(const std::string& path, const TrajectoryDataset& ds)
{
  ds.validate(path);
  const int64_t n = ds.rows();
  std::vector<uint8_t> terminals(static_cast<size_t>(n), 0);
  for (int64_t t = 0; t < ds.numTrajectories(); ++t)
    terminals[static_cast<size_t>(ds.starts[t + 1] - 1)] = 1;
  nlohmann::json meta = ds.metadata;
  meta["format_version"] = kDatasetFormatVersion;
  NpyArray term;
  term.dtype = DType::kBool;
  term.itemsize = 1;
  term.shape = {n};
  term.bytes = terminals;
  writeNpz(path, {{"locations", NpyArray::fromFloat(ds.locations, {n, 2})},
                  {"actions", NpyArray::fromFloat(ds.actions, {n, 2})},
                  {"terminals", term},
                  {"metadata", NpyArray::fromString(meta.dump(-1, ' ', true))}});
}

TrajectoryDataset loadDataset(const std::string& path)
{
  NpzReader z(path);
  for (const char* key : {"locations", "actions", "terminals"})
    if (!z.has(key))
      throw DataError(fmt::format("{}: missing required array '{}' (has: {})", path, key, fmt::join(z.names(), ", ")));
  const NpyArray loc = z.read("locations");
  const NpyArray act = z.read("actions");
  const NpyArray term = z.read("terminals");
  auto check2 = [&](const NpyArray& a, const char* name) {
    if (a.shape.size() != 2 || a.shape[1] != 2)
      throw DataError(fmt::format("{}: '{}' must have shape (N, 2), got ({})", path, name, fmt::join(a.shape, ", ")));
  };
  check2(loc, "locations");
  check2(act, "actions");
  const int64_t n = loc.shape[0];
  if (act.shape[0] != n)
    throw DataError(fmt::format("{}: 'actions' has {} rows but 'locations' has {}", path, act.shape[0], n));
  const bool term_ok = (term.shape.size() == 1 && term.shape[0] == n) ||
                       (term.shape.size() == 2 && term.shape[0] == n && term.shape[1] == 1);
  if (!term_ok)
    throw DataError(fmt::format("{}: 'terminals' must have shape ({},), got ({})", path, n, fmt::join(term.shape, ", ")));
  if (n == 0)
    throw DataError(fmt::format("{}: the dataset is empty (0 rows)", path));

  TrajectoryDataset ds;
  ds.locations = loc.toFloat();
  ds.actions = act.toFloat();
  const std::vector<double> t = term.toDouble();
  for (int64_t i = 0; i < n; ++i)
    if (t[static_cast<size_t>(i)] != 0.0)
      ds.starts.push_back(i + 1);
  if (ds.starts.back() != n)
    throw DataError(fmt::format("{}: the last row ({}) is not marked terminal: the last trajectory is incomplete", path,
                                n - 1));
  if (z.has("metadata"))
  {
    const NpyArray m = z.read("metadata");
    try
    {
      ds.metadata = nlohmann::json::parse(m.toString());
    }
    catch (const std::exception& e)
    {
      throw DataError(fmt::format("{}: 'metadata' is not valid JSON: {}", path, e.what()));
    }
    const int version = ds.metadata.value("format_version", kDatasetFormatVersion);
    if (version > kDatasetFormatVersion)
      throw DataError(fmt::format("{}: dataset format version {} is newer than this build supports ({})", path, version,
                                  kDatasetFormatVersion));
  }
  ds.validate(path);
  return ds;
}

}  // namespace data
}  // namespace pldm
