#include "pldm/envs/ant_umaze/generator.h"

#include "pldm/envs/ant_umaze/env.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <filesystem>

namespace pldm
{
namespace data
{
namespace fs = std::filesystem;

const Params<AntDatasetConfig>& AntDatasetConfig::params()
{
  using C = AntDatasetConfig;
  static const auto table =
      Params<C>()
          .add("name", &C::name, "ant_umaze_explore", {}, "recorded in the dataset's metadata")
          .add("transitions", &C::transitions, 5000000, 1, 1000000000,
               "transitions in all (whole episodes: rounded up to a multiple of trajectory_length)")
          .add("trajectory_length", &C::trajectory_length, 500, 1, 100000,
               "transitions per episode (L); each episode is a fresh reset and stores L + 1 rows")
          .add("noise", &C::noise, 1.0, 0.0, 10.0, "std of the Gaussian noise added to the expert's action")
          .add("direction_every", &C::direction_every, 10, 1, 100000, "steps between new random directions")
          .add("seed", &C::seed, 0, 0, std::numeric_limits<int64_t>::max(), "episode e draws from stream (seed, e)")
          .add("expert", &C::expert, "../expert/expert.pt", {},
               "the directional expert, relative to the config file (pldm_ant_expert train writes one; the default "
               "is the shipped config/ant_umaze/expert/expert.pt)")
          .add("batch", &C::batch, 64, 1, 4096, "ants stepped together (one expert forward pass per step)")
          .add("store_physics", &C::store_physics, true,
               "also store qpos and qvel (OGBench's locomotion sets do; the observation holds the same numbers)");
  return table;
}

AntDatasetConfig AntDatasetConfig::fromConfig(const ConfigNode& node, const std::string& base_dir)
{
  node.getEnum("env", "ant_umaze", {"ant_umaze"});  // pldm_generate's choice of environment
  AntDatasetConfig c = params().make(node);
  if (c.expert.empty())
    node.fail("expert", "is empty: name the directional expert (an expert.pt)");
  if (fs::path(c.expert).is_relative())
    c.expert = (fs::path(base_dir) / c.expert).lexically_normal().string();
  return c;
}

namespace
{
/// Starts ant k of `env` on episode e: its own stream, a uniform free cell with noise, a base reset there.
void startEpisode(env::AntUMazeEnv& env, int k, uint64_t seed, int64_t e)
{
  env.rng(k) = Rng::derive(seed, static_cast<uint64_t>(e));
  const auto cells = env.maze().freeCells();
  const auto [i, j] = cells[static_cast<size_t>(env.rng(k).uniformInt(0, static_cast<int64_t>(cells.size()) - 1))];
  const Eigen::Vector2d xy = env::noisyCellPoint(env.rng(k), i, j);
  env.baseReset(k);
  env.setXy(k, xy.x(), xy.y());
}
}  // namespace

AntDataset generateAntDataset(const AntDatasetConfig& cfg, const env::DirectionalExpert& expert,
                              const std::function<void(int64_t, int64_t)>& progress)
{
  if (const auto why = AntDatasetConfig::params().check(cfg); !why.empty())
    throw std::invalid_argument("ant dataset: " + why);
  constexpr int S = env::kAntStateDim, A = env::kAntNu, In = env::DirectionalAnt::kObsDim;
  AntDataset ds;
  ds.trajectory_length = cfg.trajectory_length;
  const int64_t E = cfg.episodes(), R = ds.rowsPerEpisode();
  ds.observations.resize(static_cast<size_t>(E * R * S));
  ds.actions.resize(static_cast<size_t>(E * R * A));
  const auto maze = env::AntMaze::uMaze();
  for (int64_t e0 = 0; e0 < E; e0 += cfg.batch)
  {
    const int n = static_cast<int>(std::min<int64_t>(cfg.batch, E - e0));
    env::AntUMazeEnv env(maze, n, cfg.seed);
    std::vector<Eigen::Vector2d> dir(static_cast<size_t>(n));
    for (int k = 0; k < n; ++k)
      startEpisode(env, k, cfg.seed, e0 + k);
    auto in = torch::empty({n, In});
    env::BatchMatrix act(n, A);
    for (int64_t t = 0; t < R; ++t)
    {
      for (int k = 0; k < n; ++k)
      {
        if (t % cfg.direction_every == 0)
          dir[static_cast<size_t>(k)] = env::randomUnitDirection(env.rng(k));
        env::directionalInput(env.states().row(k).data(), dir[static_cast<size_t>(k)], in.data_ptr<float>() + k * In);
      }
      const auto mode = expert.act(in).contiguous();
      const auto m = mode.accessor<float, 2>();
      for (int k = 0; k < n; ++k)
      {
        const int64_t row = (e0 + k) * R + t;
        for (int j = 0; j < S; ++j)
          ds.observations[static_cast<size_t>(row * S + j)] = static_cast<float>(env.states()(k, j));
        for (int j = 0; j < A; ++j)
        {
          const double noise = cfg.noise > 0.0 ? cfg.noise * env.rng(k).normal() : 0.0;
          act(k, j) = std::clamp(static_cast<double>(m[k][j]) + noise, -1.0, 1.0);
          ds.actions[static_cast<size_t>(row * A + j)] = static_cast<float>(act(k, j));
        }
      }
      env.step(act);
    }
    if (progress)
      progress(e0 + n, E);
  }
  ds.metadata = {{"config", cfg.toJson()},
                 {"protocol", "OGBench explore: new direction every direction_every steps, expert + N(0, noise^2)"},
                 {"maze", maze.text()}};
  return ds;
}

}  // namespace data
}  // namespace pldm
