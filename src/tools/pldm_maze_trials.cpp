// pldm_maze_trials: writes PointMaze planning trials (JSON): the OOD protocol (groups at D_min = 1..8 from the
// training layouts) or trials on a fixed held-out layout file, from a config in config/point_maze/eval/.

#include "pldm/envs/point_maze/trials.h"
#include "tool_common.h"

#include <filesystem>
#include <fstream>
#include <map>

int main(int argc, char** argv)
{
  CLI::App app{"Generate Diverse-PointMaze planning trials (OOD groups by D_min, or held-out layouts)."};
  std::string config_path, output;
  int64_t seed = -1;
  app.add_option("--config", config_path, "trial config YAML, e.g. config/point_maze/eval/ood_5maps.yaml")
      ->required()
      ->check(CLI::ExistingFile);
  app.add_option("--output", output, "output .json path")->required();
  app.add_option("--seed", seed, "override the config's seed")->check(CLI::NonNegativeNumber);
  return pldm::tools::runTool("pldm_maze_trials", app, argc, argv, [&]() {
    const auto set = pldm::env::trialsFromConfigFile(config_path, seed);
    const auto& trials = set.trials;
    std::ofstream(output) << pldm::env::trialSetToJson(set).dump(1) << "\n";
    std::map<std::string, int> groups;
    for (const auto& t : trials)
      ++groups[t.group];
    nlohmann::json summary;
    summary["output"] = output;
    summary["trials"] = trials.size();
    summary["groups"] = groups;
    std::printf("%s\n", summary.dump().c_str());
    return 0;
  });
}
