// pldm_generate: writes an offline Two-Rooms dataset described by a config file (config/two_rooms/datasets/).

#include "pldm/envs/two_rooms/dataset_stats.h"
#include "pldm/envs/two_rooms/generator.h"
#include "tool_common.h"

#include <chrono>
#include <cstdio>

int main(int argc, char** argv)
{
  CLI::App app{"Generate an offline Two-Rooms dataset (.npz, reference layout) from a config file."};
  std::string config_path, output;
  int64_t seed = -1, transitions = -1;
  app.add_option("--config", config_path, "dataset config YAML, e.g. config/two_rooms/datasets/good_quality.yaml")
      ->required()
      ->check(CLI::ExistingFile);
  app.add_option("--output", output, "output .npz path (written atomically)")->required();
  app.add_option("--seed", seed, "override the config's seed")->check(CLI::NonNegativeNumber);
  app.add_option("--transitions", transitions, "override the config's transition count")->check(CLI::PositiveNumber);
  return pldm::tools::runTool("pldm_generate", app, argc, argv, [&]() {
    pldm::ConfigNode root = pldm::ConfigNode::loadFile(config_path);
    auto cfg = pldm::data::TwoRoomsDatasetConfig::fromConfig(root);
    root.checkNoUnknownKeys();
    if (seed >= 0)
      cfg.seed = static_cast<uint64_t>(seed);
    if (transitions > 0)
      cfg.transitions = transitions;
    std::fprintf(stderr, "[pldm_generate] %s: %lld trajectories x %d rows (episode_length %d), seed %llu -> %s\n",
                 cfg.name.c_str(), static_cast<long long>(cfg.numTrajectories()), cfg.rowsPerTrajectory(),
                 cfg.episode_length, static_cast<unsigned long long>(cfg.seed), output.c_str());
    const auto t0 = std::chrono::steady_clock::now();
    pldm::tools::ProgressLine progress("pldm_generate", "trajectories");
    pldm::data::TrajectoryDataset ds = pldm::data::generateTwoRoomsDataset(cfg, std::ref(progress));
    const double gen_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    ds.metadata["config_file"] = config_path;
    pldm::data::saveDataset(output, ds);
    const auto stats = pldm::data::computeStats(ds, cfg.geometry);
    nlohmann::json j = stats.toJson();
    j["output"] = output;
    j["generation_seconds"] = gen_s;
    std::printf("%s\n", j.dump().c_str());
    return 0;
  });
}
