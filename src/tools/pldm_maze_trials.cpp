// pldm_maze_trials: writes PointMaze planning trials (JSON): the OOD protocol (groups at D_min = 1..8 from the
// training layouts) or trials on a fixed held-out layout file, from a config in config/point_maze/eval/.

#include "pldm/env/maze_layout.h"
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
    namespace fs = std::filesystem;
    pldm::ConfigNode root = pldm::ConfigNode::loadFile(config_path);
    const fs::path dir = fs::path(config_path).parent_path();
    const std::string mode = root.getEnum("mode", "ood", {"ood", "heldout"});
    auto resolve = [&](const std::string& p) { return fs::path(p).is_absolute() ? p : (dir / p).lexically_normal().string(); };
    const std::string train_file = root.getString("train_layouts", "");
    if (train_file.empty())
      root.fail("train_layouts", "is missing (layout file of the training set)");
    const std::string eval_file = root.getString("eval_layouts", "");
    uint64_t s = static_cast<uint64_t>(root.getInt("seed", 0, 0, std::numeric_limits<int64_t>::max()));
    const auto tcfg = pldm::env::TrialGeneratorConfig::fromConfig(root.child("trials"));
    const auto gcfg = pldm::env::LayoutGeneratorConfig::fromConfig(root.child("generator"));
    root.checkNoUnknownKeys();
    if (mode == "heldout" && eval_file.empty())
      root.fail("eval_layouts", "is required when mode = heldout");
    if (seed >= 0)
      s = static_cast<uint64_t>(seed);
    const auto train = pldm::env::loadLayoutFile(resolve(train_file));
    pldm::Rng rng(s);
    std::vector<pldm::env::MazeTrial> trials =
        mode == "ood" ? pldm::env::generateOodTrials(train, tcfg, gcfg, rng)
                      : pldm::env::generateTrials(pldm::env::loadLayoutFile(resolve(eval_file)), train, tcfg,
                                                  "heldout", rng);
    nlohmann::json j;
    j["mode"] = mode;
    j["seed"] = s;
    j["config_file"] = config_path;
    j["trial_config"] = tcfg.toJson();
    j["trials"] = pldm::env::trialsToJson(trials);
    std::ofstream(output) << j.dump(1) << "\n";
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
