#include "pldm/envs/point_maze/trials.h"

#include "pldm/common/config.h"
#include "pldm/common/rng.h"

#include <fmt/format.h>

#include <filesystem>
#include <fstream>
#include <limits>

namespace pldm
{
namespace env
{
MazeTrialSet trialsFromConfigFile(const std::string& path, int64_t seed_override)
{
  namespace fs = std::filesystem;
  ConfigNode root = ConfigNode::loadFile(path);
  const fs::path dir = fs::path(path).parent_path();
  MazeTrialSet set;
  set.mode = root.getEnum("mode", "ood", {"ood", "heldout"});
  auto resolve = [&](const std::string& p) { return fs::path(p).is_absolute() ? p : (dir / p).lexically_normal().string(); };
  const std::string train_file = root.getString("train_layouts", "");
  if (train_file.empty())
    root.fail("train_layouts", "is missing (layout file of the training set)");
  const std::string eval_file = root.getString("eval_layouts", "");
  set.seed = static_cast<uint64_t>(root.getInt("seed", 0, 0, std::numeric_limits<int64_t>::max()));
  const auto tcfg = TrialGeneratorConfig::fromConfig(root.child("trials"));
  const auto gcfg = LayoutGeneratorConfig::fromConfig(root.child("generator"));
  root.checkNoUnknownKeys();
  if (set.mode == "heldout" && eval_file.empty())
    root.fail("eval_layouts", "is required when mode = heldout");
  if (seed_override >= 0)
    set.seed = static_cast<uint64_t>(seed_override);
  const auto train = loadLayoutFile(resolve(train_file));
  const auto eval = set.mode == "ood" ? std::vector<MazeLayout>() : loadLayoutFile(resolve(eval_file));
  Rng rng(set.seed);
  try
  {
    set.trials = set.mode == "ood" ? generateOodTrials(train, tcfg, gcfg, rng)
                                   : generateTrials(eval, train, tcfg, "heldout", rng);
  }
  catch (const std::runtime_error& e)
  {
    // The generators' "no layout met the constraints" / "a D_min group cannot be filled": knobs of this file.
    throw ConfigError(fmt::format("{}: cannot generate its trials: {}", path, e.what()));
  }
  set.source = path;
  set.trial_config = tcfg.toJson();
  return set;
}

MazeTrialSet loadTrialSet(const std::string& path, int64_t seed_override)
{
  namespace fs = std::filesystem;
  if (!fs::exists(path))
    throw ConfigError(fmt::format("{}: no such trials file or trial config", path));
  if (fs::path(path).extension() != ".json")
    return trialsFromConfigFile(path, seed_override);
  nlohmann::json j;
  try
  {
    std::ifstream in(path);
    j = nlohmann::json::parse(in);
  }
  catch (const std::exception& e)
  {
    throw ConfigError(fmt::format("{}: not a readable trials JSON: {}", path, e.what()));
  }
  if (!j.is_object() || !j.contains("trials"))
    throw ConfigError(fmt::format("{}: a trials JSON needs a `trials` list (pldm_maze_trials output)", path));
  MazeTrialSet set;
  set.source = path;
  try
  {
    set.mode = j.value("mode", std::string("file"));
    set.seed = j.value("seed", uint64_t(0));
    set.trial_config = j.value("trial_config", nlohmann::json::object());
  }
  catch (const nlohmann::json::exception& e)  // e.g. a string seed
  {
    throw ConfigError(fmt::format("{}: bad trials file header: {}", path, e.what()));
  }
  try
  {
    set.trials = trialsFromJson(j.at("trials"));
  }
  catch (const std::exception& e)
  {
    throw ConfigError(fmt::format("{}: bad trials: {}", path, e.what()));
  }
  if (set.trials.empty())
    throw ConfigError(fmt::format("{}: holds no trials", path));
  return set;
}

MazeTrialSet trialsOnLayout(const MazeLayout& layout, const std::vector<MazeLayout>& train, int n, uint64_t seed)
{
  if (n < 1)
    throw ConfigError(fmt::format("trials on layout {}: {} trials requested", layout.compact(), n));
  TrialGeneratorConfig tc;
  tc.trials_per_layout = n;
  Rng rng(seed);
  MazeTrialSet set;
  set.mode = "layout";
  set.seed = seed;
  set.source = "layout " + layout.compact();
  set.trial_config = tc.toJson();
  set.trials = generateTrials({layout}, train, tc, "layout", rng);
  return set;
}

nlohmann::json trialSetToJson(const MazeTrialSet& set)
{
  return {{"mode", set.mode},
          {"seed", set.seed},
          {"config_file", set.source},
          {"trial_config", set.trial_config},
          {"trials", trialsToJson(set.trials)}};
}

}  // namespace env
}  // namespace pldm
