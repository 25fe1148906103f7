// pldm_generate_maze: writes an offline Diverse-PointMaze dataset described by a config file
// (config/point_maze/datasets/).

#include "pldm/envs/point_maze/generator.h"
#include "tool_common.h"

#include <chrono>
#include <cstdio>
#include <filesystem>

int main(int argc, char** argv)
{
  CLI::App app{"Generate an offline Diverse-PointMaze dataset (.npz: states, actions, layouts; images optional)."};
  std::string config_path, output;
  int64_t seed = -1, transitions = -1;
  bool images = false;
  app.add_option("--config", config_path, "dataset config YAML, e.g. config/point_maze/datasets/maze_5maps.yaml")
      ->required()
      ->check(CLI::ExistingFile);
  app.add_option("--output", output, "output .npz path (written atomically)")->required();
  app.add_option("--seed", seed, "override the config's seed")->check(CLI::NonNegativeNumber);
  app.add_option("--transitions", transitions, "override the config's transition count")->check(CLI::PositiveNumber);
  app.add_flag("--store-images", images, "also render and store every frame (small sets only; see max_image_gib)");
  return pldm::tools::runTool("pldm_generate_maze", app, argc, argv, [&]() {
    pldm::ConfigNode root = pldm::ConfigNode::loadFile(config_path);
    const std::string dir = std::filesystem::path(config_path).parent_path().string();
    auto cfg = pldm::data::MazeDatasetConfig::fromConfig(root, dir.empty() ? "." : dir);
    root.checkNoUnknownKeys();
    if (seed >= 0)
      cfg.seed = static_cast<uint64_t>(seed);
    if (transitions > 0)
      cfg.transitions = transitions;
    if (images)
      cfg.store_images = true;
    cfg.validate(config_path + " (with command-line overrides)");
    std::fprintf(stderr, "[pldm_generate_maze] %s: %zu layouts x %lld episodes x %d steps, seed %llu, images %s -> %s\n",
                 cfg.name.c_str(), cfg.layouts.size(), static_cast<long long>(cfg.episodesPerLayout()),
                 cfg.episode_length, static_cast<unsigned long long>(cfg.seed),
                 cfg.store_images ? pldm::env::toString(cfg.backend).c_str() : "not stored", output.c_str());
    const auto t0 = std::chrono::steady_clock::now();
    pldm::tools::ProgressLine progress("pldm_generate_maze", "episodes");
    pldm::data::MazeDataset ds = pldm::data::generateMazeDataset(cfg, std::ref(progress));
    const double gen_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    ds.metadata["config_file"] = config_path;
    pldm::data::saveMazeDataset(output, ds);
    double speed = 0.0, act = 0.0;
    for (int64_t e = 0; e < ds.numEpisodes(); ++e)
      for (int t = 0; t < ds.episode_length; ++t)
      {
        const float* s = ds.state(e, t + 1);
        const float* a = ds.action(e, t);
        speed += std::hypot(s[2], s[3]);
        act += std::hypot(a[0], a[1]);
      }
    nlohmann::json j;
    j["output"] = output;
    j["episodes"] = ds.numEpisodes();
    j["transitions"] = ds.numTransitions();
    j["layouts"] = ds.layouts.size();
    j["images_stored"] = !ds.images.empty();
    j["mean_speed"] = speed / ds.numTransitions();
    j["mean_action_norm"] = act / ds.numTransitions();
    j["generation_seconds"] = gen_s;
    std::printf("%s\n", j.dump().c_str());
    return 0;
  });
}
