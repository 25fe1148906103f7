/// Prints a hash of every random stream the datasets and tasks draw from (Two-Rooms datasets, a Two-Rooms episode
/// with wall slides, PointMaze trials and a PointMaze dataset), as one JSON object. The GCC build and the clang build
/// (test/fuzz/CMakeLists.txt) print the same hashes exactly when both draw the same numbers in the same order: a
/// call that draws twice among its arguments, which C++ leaves unsequenced, shows up as a difference
/// (`scripts/fuzz.sh` compares them).
/// Usage: pldm_draw_hash <repository root>

#include "pldm/common/config.h"
#include "pldm/envs/point_maze/generator.h"
#include "pldm/envs/point_maze/trials.h"
#include "pldm/envs/two_rooms/env.h"
#include "pldm/envs/two_rooms/generator.h"

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <cstdint>
#include <cstring>
#include <iostream>
#include <string>
#include <vector>

namespace
{
using namespace pldm;

/// FNV-1a over the bytes of a vector of plain values.
template <class T>
uint64_t fnv(const std::vector<T>& v, uint64_t h = 1469598103934665603ULL)
{
  const auto* p = reinterpret_cast<const unsigned char*>(v.data());
  for (size_t i = 0; i < v.size() * sizeof(T); ++i)
    h = (h ^ p[i]) * 1099511628211ULL;
  return h;
}

std::string hex(uint64_t h) { return fmt::format("{:016x}", h); }

/// A small dataset of a shipped Two-Rooms config (its seed, its knobs, fewer transitions).
std::string twoRoomsDataset(const std::string& root, const std::string& name)
{
  auto cfg = data::TwoRoomsDatasetConfig::fromConfig(
      ConfigNode::loadFile(root + "/config/two_rooms/datasets/" + name + ".yaml"));
  cfg.transitions = 20000;
  const auto ds = data::generateTwoRoomsDataset(cfg);
  return hex(fnv(ds.actions, fnv(ds.locations)));
}

/// 50 steps of 16 robots with random actions in the slide collision model (the wall jitter draws).
std::string twoRoomsEpisode()
{
  env::TwoRoomsEnv e(env::TwoRoomsGeometry(), 16, env::CollisionModel::kSlide, 3);
  Rng rng(11);
  env::BatchMatrix s(16, 2), a(16, 2);
  const double xs[4] = {8.0, 20.0, 44.0, 56.0};  // two columns in each room, clear of the middle wall
  for (int i = 0; i < 16; ++i)
  {
    s(i, 0) = xs[i % 4];
    s(i, 1) = xs[i / 4];
  }
  std::vector<double> trace;
  e.reset(s);
  for (int t = 0; t < 50; ++t)
  {
    for (int i = 0; i < 16; ++i)
      for (int k = 0; k < 2; ++k)
        a(i, k) = 4.0 * rng.normal();
    e.step(a);
    trace.insert(trace.end(), e.states().data(), e.states().data() + e.states().size());
  }
  return hex(fnv(trace));
}

/// Trials on the first layout of the shipped 5-layout file (start and goal jitter).
std::string mazeTrials(const std::string& root)
{
  const auto layouts = env::loadLayoutFile(root + "/config/point_maze/layouts/train_5.yaml");
  const auto set = env::trialsOnLayout(layouts.at(0), layouts, 20, 5);
  std::vector<double> v;
  for (const auto& t : set.trials)
    v.insert(v.end(), {t.start[0], t.start[1], t.goal[0], t.goal[1]});
  return hex(fnv(v));
}

/// A few episodes of the shipped tiny maze dataset config (MuJoCo physics, random actions).
std::string mazeDataset(const std::string& root)
{
  const std::string dir = root + "/config/point_maze/datasets";
  auto cfg = data::MazeDatasetConfig::fromConfig(ConfigNode::loadFile(dir + "/maze_5maps_tiny.yaml"), dir);
  cfg.transitions = 10 * cfg.episode_length * static_cast<int64_t>(cfg.layouts.size());
  cfg.store_images = false;
  const auto ds = data::generateMazeDataset(cfg);
  return hex(fnv(ds.actions, fnv(ds.observations)));
}
}  // namespace

int main(int argc, char** argv)
{
  if (argc != 2)
  {
    std::cerr << "usage: pldm_draw_hash <repository root>\n";
    return 2;
  }
  const std::string root = argv[1];
  try
  {
    const nlohmann::json out = {{"two_rooms_good_quality", twoRoomsDataset(root, "good_quality")},
                                {"two_rooms_wc0", twoRoomsDataset(root, "wc0")},
                                {"two_rooms_episode", twoRoomsEpisode()},
                                {"maze_trials", mazeTrials(root)},
                                {"maze_dataset", mazeDataset(root)}};
    std::cout << out.dump() << "\n";
  }
  catch (const std::exception& e)
  {
    std::cerr << "pldm_draw_hash: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
