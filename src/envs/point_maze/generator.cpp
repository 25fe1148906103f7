#include "pldm/envs/point_maze/generator.h"

#include <fmt/format.h>

#include <cmath>
#include <filesystem>

namespace pldm
{
namespace data
{
const Params<MazeDatasetConfig>& MazeDatasetConfig::params()
{
  using C = MazeDatasetConfig;
  static const auto table =
      Params<C>()
          .add("name", &C::name, "maze_5maps", {}, "the dataset's name")
          .add("num_layouts", &C::num_layouts, 0, 0, 100000, "use the first N layouts of the file (0 = all)")
          .add("transitions", &C::transitions, 1000000, 1, 2000000000,
               "agent steps in total: episodes = transitions / episode_length, split evenly over the layouts")
          .add("episode_length", &C::episode_length, 100, 1, 100000, "agent steps per episode (one more state)")
          .add("seed", &C::seed, 0, 0, std::numeric_limits<int64_t>::max(), "the generator's random stream")
          .add("start_jitter", &C::start_jitter, 0.1, 0.0, 0.29, "d4rl's reset: qpos = cell index + U(-jitter, jitter)")
          .add("max_start_speed", &C::max_start_speed, 5.0, 0.0, 100.0, "initial |qvel| ~ U[0, this]")
          .add("max_action_norm", &C::max_action_norm, 1.0, 0.0, 1.0, "|action| ~ U[0, this]")
          .add("store_images", &C::store_images, false, "also render and store every frame (small sets only)")
          .add("max_image_gib", &C::max_image_gib, 2.0, 0.0, 64.0, "refuse store_images beyond this many GiB of frames")
          .add("batch_envs", &C::batch_envs, 256, 1, 100000, "environments stepped together");
  return table;
}

MazeDatasetConfig MazeDatasetConfig::fromConfig(const ConfigNode& root, const std::string& config_dir)
{
  MazeDatasetConfig c;
  root.getEnum("env", "point_maze", {"point_maze"});  // pldm_generate's choice of environment
  params().read(root, c);
  const std::string rel = root.getString("layouts", "");
  if (rel.empty())
    root.fail("layouts", "is missing (path of a layout file, relative to the config file)");
  const std::filesystem::path p(rel);
  c.layouts_file = (p.is_absolute() ? p : std::filesystem::path(config_dir) / p).lexically_normal().string();
  c.physics = env::PointMazePhysics::fromConfig(root.child("physics"));
  c.camera = env::MazeCameraConfig::fromConfig(root.child("render"));
  c.backend = env::renderBackendFromString(root.child("render").getEnum("backend", "fast", {"fast", "mujoco"}));
  try
  {
    c.layouts = env::loadLayoutFile(c.layouts_file);
  }
  catch (const std::exception& e)
  {
    root.fail("layouts", fmt::format("= '{}': {}", c.layouts_file, e.what()));
  }
  if (c.num_layouts > static_cast<int>(c.layouts.size()))
    root.fail("num_layouts", fmt::format("= {} exceeds the {} layouts in {}", c.num_layouts, c.layouts.size(),
                                         c.layouts_file));
  if (c.num_layouts > 0)
    c.layouts.resize(c.num_layouts);
  c.validate(root.source());
  return c;
}

void MazeDatasetConfig::validate(const std::string& source) const
{
  const int64_t per = static_cast<int64_t>(layouts.size()) * episode_length;
  if (layouts.empty())
    throw ConfigError(fmt::format("{}: layouts: no layouts", source));
  if (transitions % per != 0)
    throw ConfigError(fmt::format("{}: transitions = {} must be a multiple of num_layouts x episode_length = {} x {} "
                                  "= {} (whole episodes, the same number per layout)",
                                  source, transitions, layouts.size(), episode_length, per));
  const double gib = static_cast<double>(numEpisodes()) * (episode_length + 1) * 3.0 * camera.out * camera.out /
                     (1024.0 * 1024.0 * 1024.0);
  if (store_images && gib > max_image_gib)
    throw ConfigError(fmt::format("{}: store_images: the frames would take {:.2f} GiB > max_image_gib = {}; keep "
                                  "store_images false (frames are re-rendered on load)",
                                  source, gib, max_image_gib));
}

nlohmann::json MazeDatasetConfig::toJson() const
{
  nlohmann::json j = params().toJson(*this);
  // How the data were made, not how fast: the metadata has never held these.
  j.erase("max_image_gib"), j.erase("batch_envs");
  j["layouts_file"] = layouts_file;
  j["num_layouts"] = layouts.size();
  j["physics"] = physics.toJson();
  j["render"] = camera.toJson();
  j["render"]["backend"] = env::toString(backend);
  return j;
}

MazeDataset generateMazeDataset(const MazeDatasetConfig& cfg, const MazeProgressFn& progress)
{
  cfg.validate("generateMazeDataset");
  MazeDataset ds;
  ds.episode_length = cfg.episode_length;
  ds.image_size = cfg.camera.out;
  for (const auto& l : cfg.layouts)
    ds.layouts.push_back(l.key());
  const int64_t E = cfg.numEpisodes(), per_layout = cfg.episodesPerLayout();
  const int L = cfg.episode_length;
  ds.observations.resize(E * (L + 1) * 4);
  ds.actions.resize(E * L * 2);
  ds.map_idx.resize(E);
  int64_t done = 0;
  for (size_t li = 0; li < cfg.layouts.size(); ++li)
  {
    const auto open = cfg.layouts[li].openCells();
    for (int64_t b0 = 0; b0 < per_layout; b0 += cfg.batch_envs)
    {
      const int n = static_cast<int>(std::min<int64_t>(cfg.batch_envs, per_layout - b0));
      env::PointMazeEnv env({cfg.layouts[li]}, n, cfg.seed, cfg.physics, cfg.camera, cfg.backend);
      std::vector<Rng> rngs;
      env::BatchMatrix s(n, 4), a(n, 2);
      for (int k = 0; k < n; ++k)
      {
        const int64_t e = static_cast<int64_t>(li) * per_layout + b0 + k;
        ds.map_idx[e] = static_cast<int64_t>(li);
        rngs.push_back(Rng::derive(cfg.seed, static_cast<uint64_t>(e)));
        Rng& r = rngs.back();
        const env::Cell c = open[r.uniformInt(0, static_cast<int64_t>(open.size()) - 1)];
        s(k, 0) = c.i + r.uniform(-cfg.start_jitter, cfg.start_jitter);
        s(k, 1) = c.j + r.uniform(-cfg.start_jitter, cfg.start_jitter);
        const double speed = r.uniform(0.0, cfg.max_start_speed), ang = r.uniform(0.0, 2.0 * M_PI);
        s(k, 2) = speed * std::cos(ang);
        s(k, 3) = speed * std::sin(ang);
      }
      env.reset(s);
      for (int t = 0; t <= L; ++t)
      {
        const auto& st = env.states();
        for (int k = 0; k < n; ++k)
        {
          const int64_t e = static_cast<int64_t>(li) * per_layout + b0 + k;
          for (int c = 0; c < 4; ++c)
            ds.observations[(e * (L + 1) + t) * 4 + c] = static_cast<float>(st(k, c));
        }
        if (t == L)
          break;
        for (int k = 0; k < n; ++k)
        {
          const double norm = rngs[k].uniform(0.0, cfg.max_action_norm), ang = rngs[k].uniform(0.0, 2.0 * M_PI);
          // Components of a norm <= 1 vector are inside [-1, 1]; the clamp only removes rounding excess.
          a(k, 0) = std::clamp(norm * std::cos(ang), -1.0, 1.0);
          a(k, 1) = std::clamp(norm * std::sin(ang), -1.0, 1.0);
          const int64_t e = static_cast<int64_t>(li) * per_layout + b0 + k;
          ds.actions[(e * L + t) * 2 + 0] = static_cast<float>(a(k, 0));
          ds.actions[(e * L + t) * 2 + 1] = static_cast<float>(a(k, 1));
        }
        // The env steps with the float-rounded actions that are stored, so that a replay reproduces the data.
        for (int k = 0; k < n; ++k)
          for (int c = 0; c < 2; ++c)
          {
            const int64_t e = static_cast<int64_t>(li) * per_layout + b0 + k;
            a(k, c) = ds.actions[(e * L + t) * 2 + c];
          }
        env.step(a);
      }
      done += n;
      if (progress)
        progress(done, E);
    }
  }
  ds.metadata["generator"] = cfg.toJson();
  ds.metadata["seed"] = cfg.seed;
  ds.metadata["physics"] = cfg.physics.toJson();
  ds.metadata["render"] = cfg.camera.toJson();
  if (cfg.store_images)
    renderMazeImages(ds, cfg.camera, cfg.physics, cfg.backend, progress);
  return ds;
}

void renderMazeImages(MazeDataset& ds, const env::MazeCameraConfig& cam, const env::PointMazePhysics& physics,
                      env::MazeRenderBackend backend, const MazeProgressFn& progress)
{
  const int64_t E = ds.numEpisodes(), F = ds.episode_length + 1, fb = 3LL * cam.out * cam.out;
  ds.image_size = cam.out;
  ds.images.assign(E * F * fb, 0);
  std::vector<env::MazeLayout> layouts;
  for (const auto& k : ds.layouts)
    layouts.push_back(env::MazeLayout::parse(k));
  env::PointMazeEnv env(layouts, static_cast<int>(layouts.size()), 0, physics, cam, backend);
  for (int64_t e = 0; e < E; ++e)
  {
    for (int t = 0; t < F; ++t)
    {
      const float* s = ds.state(e, t);
      env.renderAt(static_cast<int>(ds.map_idx[e]), s[0], s[1], &ds.images[(e * F + t) * fb]);
    }
    if (progress)
      progress(e + 1, E);
  }
  ds.metadata["render"] = cam.toJson();
  ds.metadata["render"]["backend"] = env::toString(backend);
}

MazeFrameRenderer::MazeFrameRenderer(const MazeDataset& ds, const env::MazeCameraConfig& cam,
                                     const env::PointMazePhysics& physics)
  : ds_(ds), cam_(cam)
{
  fast_ = std::make_unique<env::FastMazeRenderer>(cam, env::buildMazeSprite(cam, physics));
  for (const auto& k : ds.layouts)
  {
    env::PointMazeModel model(env::MazeLayout::parse(k), physics, cam);
    backgrounds_.push_back(env::buildMazeBackground(model));
  }
}

void MazeFrameRenderer::render(int64_t episode, int t, uint8_t* out) const
{
  if (episode < 0 || episode >= ds_.numEpisodes() || t < 0 || t > ds_.episode_length)
    throw std::out_of_range(fmt::format("MazeFrameRenderer: frame ({}, {}) outside {} episodes x {} frames", episode,
                                        t, ds_.numEpisodes(), ds_.episode_length + 1));
  const float* s = ds_.state(episode, t);
  fast_->render(*backgrounds_[ds_.map_idx[episode]], s[0], s[1], out);
}

}  // namespace data
}  // namespace pldm
