#include "pldm/envs/point_maze/dataset.h"

#include "pldm/envs/point_maze/layout.h"

#include <fmt/format.h>

#include <cmath>
#include <cstring>

namespace pldm
{
namespace data
{
void MazeDataset::validate(const std::string& what) const
{
  auto bad = [&](const std::string& m) { throw DataError(fmt::format("{}: {}", what, m)); };
  const int64_t E = numEpisodes();
  if (E == 0)
    bad("no episodes");
  if (episode_length < 1)
    bad(fmt::format("episode_length = {} must be >= 1", episode_length));
  if (static_cast<int64_t>(observations.size()) != E * (episode_length + 1) * 4)
    bad(fmt::format("observations hold {} floats, expected {} episodes x {} states x 4", observations.size(), E,
                    episode_length + 1));
  if (static_cast<int64_t>(actions.size()) != E * episode_length * 2)
    bad(fmt::format("actions hold {} floats, expected {} episodes x {} x 2", actions.size(), E, episode_length));
  if (!images.empty() && static_cast<int64_t>(images.size()) != E * (episode_length + 1) * frameBytes())
    bad(fmt::format("images hold {} bytes, expected {} episodes x {} frames x {}", images.size(), E,
                    episode_length + 1, frameBytes()));
  if (layouts.empty())
    bad("no layouts");
  for (size_t k = 0; k < layouts.size(); ++k)
  {
    try
    {
      env::MazeLayout::parse(layouts[k]);
    }
    catch (const std::exception& e)
    {
      bad(fmt::format("layouts[{}]: {}", k, e.what()));
    }
  }
  for (int64_t e = 0; e < E; ++e)
    if (map_idx[e] < 0 || map_idx[e] >= static_cast<int64_t>(layouts.size()))
      bad(fmt::format("map_idx[{}] = {} is not a layout index (0..{})", e, map_idx[e], layouts.size() - 1));
  for (float v : observations)
    if (!std::isfinite(v))
      bad("non-finite observation");
  for (float v : actions)
    if (!std::isfinite(v))
      bad("non-finite action");
}

void saveMazeDataset(const std::string& path, const MazeDataset& ds)
{
  ds.validate("saveMazeDataset(" + path + ")");
  const int64_t E = ds.numEpisodes(), L = ds.episode_length;
  nlohmann::json meta = ds.metadata;
  meta["env"] = "point_maze";
  meta["format_version"] = kMazeDatasetFormatVersion;
  meta["layouts"] = ds.layouts;
  meta["episode_length"] = L;
  meta["image_size"] = ds.image_size;
  meta["images_stored"] = !ds.images.empty();
  NpyArray idx;
  idx.dtype = DType::kInt64;
  idx.itemsize = 8;
  idx.shape = {E};
  idx.bytes.resize(E * 8);
  std::memcpy(idx.bytes.data(), ds.map_idx.data(), idx.bytes.size());
  std::vector<std::pair<std::string, NpyArray>> arrays;
  arrays.emplace_back("observations", NpyArray::fromFloat(ds.observations, {E, L + 1, 4}));
  arrays.emplace_back("actions", NpyArray::fromFloat(ds.actions, {E, L, 2}));
  arrays.emplace_back("map_idx", std::move(idx));
  arrays.emplace_back("metadata", NpyArray::fromString(meta.dump()));
  if (!ds.images.empty())
    arrays.emplace_back("images", NpyArray::fromUInt8(ds.images, {E, L + 1, 3, ds.image_size, ds.image_size}));
  writeNpz(path, arrays);
}

MazeDataset loadMazeDataset(const std::string& path, bool load_images)
{
  NpzReader r(path);
  for (const char* k : {"observations", "actions", "map_idx", "metadata"})
    if (!r.has(k))
      throw DataError(fmt::format("{}: not a maze dataset (member '{}' is missing)", path, k));
  MazeDataset ds;
  try
  {
    ds.metadata = nlohmann::json::parse(r.read("metadata").toString());
    ds.layouts = ds.metadata.at("layouts").get<std::vector<std::string>>();
    ds.episode_length = ds.metadata.at("episode_length").get<int>();
    ds.image_size = ds.metadata.value("image_size", 64);
  }
  catch (const nlohmann::json::exception& e)
  {
    throw DataError(fmt::format("{}: bad metadata: {}", path, e.what()));
  }
  if (ds.metadata.value("env", "") != "point_maze")
    throw DataError(fmt::format("{}: metadata env is '{}', not point_maze", path, ds.metadata.value("env", "")));
  const NpyArray obs = r.read("observations");
  const NpyArray act = r.read("actions");
  if (obs.shape.size() != 3 || obs.shape[1] != ds.episode_length + 1 || obs.shape[2] != 4)
    throw DataError(fmt::format("{}: observations must be (E, {}, 4)", path, ds.episode_length + 1));
  if (act.shape.size() != 3 || act.shape[0] != obs.shape[0] || act.shape[1] != ds.episode_length || act.shape[2] != 2)
    throw DataError(fmt::format("{}: actions must be (E, {}, 2) with E = {}", path, ds.episode_length, obs.shape[0]));
  ds.observations = obs.toFloat();
  ds.actions = act.toFloat();
  for (double v : r.read("map_idx").toDouble())
    ds.map_idx.push_back(static_cast<int64_t>(v));
  if (load_images && r.has("images"))
  {
    NpyArray img = r.read("images");
    if (img.dtype != DType::kUInt8)
      throw DataError(fmt::format("{}: images must be uint8", path));
    ds.images = std::move(img.bytes);
  }
  ds.validate(path);
  return ds;
}

}  // namespace data
}  // namespace pldm
