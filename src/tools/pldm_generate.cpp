// pldm_generate: writes the offline dataset a dataset config describes (config/<env>/datasets/), for any registered
// environment; the config's `env:` names it.

#include "pldm/builtins.h"
#include "pldm/common/config.h"
#include "pldm/envs/registry.h"
#include "tool_common.h"


#include <chrono>
#include <cstdio>
#include <filesystem>

int main(int argc, char** argv)
{
  CLI::App app{"Generate an offline dataset (.npz) from a dataset config; its `env:` names the environment."};
  std::string config_path, output, env_name;
  int64_t seed = -1, transitions = -1;
  bool images = false;
  app.add_option("--config", config_path, "dataset config YAML, e.g. config/two_rooms/datasets/good_quality.yaml, "
                                          "config/point_maze/datasets/maze_5maps.yaml")
      ->required()
      ->check(CLI::ExistingFile);
  app.add_option("--output", output, "output .npz path (written atomically)")->required();
  app.add_option("--env", env_name, "the environment, for a config without `env:` (must agree with it otherwise)");
  app.add_option("--seed", seed, "override the config's seed")->check(CLI::NonNegativeNumber);
  app.add_option("--transitions", transitions, "override the config's transition count")->check(CLI::PositiveNumber);
  app.add_flag("--store-images", images, "also render and store every frame (environments that render on load; "
                                         "small sets only)");
  return pldm::tools::runTool("pldm_generate", app, argc, argv, [&]() {
    pldm::registerBuiltins();
    const pldm::ConfigNode root = pldm::ConfigNode::loadFile(config_path);
    // The config's env: wins; --env must agree with it, or stands in for a config that has none.
    const std::string from_config = root.getString("env", "");
    if (!from_config.empty() && !env_name.empty() && from_config != env_name)
      root.fail("env", fmt::format("= {}, but --env {}", from_config, env_name));
    if (from_config.empty() && env_name.empty())
      root.fail("env", fmt::format("is missing: name the environment ({}) in the config or with --env",
                                   pldm::envs::registry().listing()));
    const auto& entry = pldm::envs::registry().at(from_config.empty() ? env_name : from_config);
    if (!entry.generate)
      throw std::invalid_argument(fmt::format("env `{}` has no dataset generator", entry.name));
    pldm::envs::GenerateRequest request;
    request.config = &root;
    request.config_file = config_path;
    const std::string dir = std::filesystem::path(config_path).parent_path().string();
    request.base_dir = dir.empty() ? "." : dir;
    request.output = output;
    request.seed = seed;
    request.transitions = transitions;
    request.store_images = images;
    request.log = [](const std::string& line) { std::fprintf(stderr, "[pldm_generate] %s\n", line.c_str()); };
    pldm::tools::ProgressLine progress("pldm_generate", entry.generate_unit);
    request.progress = std::ref(progress);
    const auto t0 = std::chrono::steady_clock::now();
    nlohmann::json j = entry.generate(request);
    j["env"] = entry.name;
    j["output"] = output;
    j["generation_seconds"] = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    std::printf("%s\n", j.dump().c_str());
    return 0;
  });
}
