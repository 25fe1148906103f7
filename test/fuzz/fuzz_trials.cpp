/// @file fuzz_trials.cpp
/// Fuzzes planning-trial files. loadTrialSet() picks the reader by extension (src/envs/point_maze/trials.cpp), so
/// each input is written twice: as trials.json (a pldm_maze_trials output; refusals are pldm::ConfigError) and as
/// trials.yaml (a trial config, generated from its seed; refusals are ConfigError, or LayoutError from the layout
/// files it names). trialsFromJson() also gets the parsed JSON directly; it refuses with std::invalid_argument,
/// as test_maze_layout.cpp pins (LayoutError is one too).
///
/// A trial config names its layout files relative to itself: the harness writes train_5.yaml (the paper's five
/// training layouts) next to it, and the seeds say `train_layouts: train_5.yaml`.

#include "fuzz_util.h"

#include "pldm/common/config.h"
#include "pldm/envs/point_maze/layout.h"
#include "pldm/envs/point_maze/trials.h"

#include <nlohmann/json.hpp>
#include <yaml-cpp/yaml.h>

#include <optional>
#include <stdexcept>
#include <string>

namespace
{
using pldm::ConfigError;
using pldm::env::LayoutError;
using pldm::env::MazeLayout;
using pldm::env::MazeTrial;

const char kTrainLayouts[] = R"(name: train_5
layouts:
  - "####/#OOO/OO#O/#O#O"
  - "OO##/#OOO/OOOO/OO##"
  - "#OO#/OOOO/##OO/##OO"
  - "O###/OOOO/O##O/OO##"
  - "##OO/##O#/#OOO/#OO#"
)";

void checkTrials(const std::vector<MazeTrial>& trials)
{
  for (const auto& t : trials)
  {
    const MazeLayout m = MazeLayout::parse(t.layout);  // stored as a key that parses
    for (const auto& q : {t.start, t.goal})
    {
      const auto c = pldm::env::cellOf(q);
      PLDM_FUZZ_EXPECT(m.inside(c.i, c.j) && m.isOpen(c.i, c.j));
    }
  }
  // The writer's JSON reads back as the same trials.
  const auto back = pldm::env::trialsFromJson(pldm::env::trialsToJson(trials));
  PLDM_FUZZ_EXPECT(back.size() == trials.size());
  for (size_t k = 0; k < trials.size(); ++k)
    PLDM_FUZZ_EXPECT(back[k].layout == trials[k].layout && back[k].start == trials[k].start &&
                     back[k].goal == trials[k].goal && back[k].group == trials[k].group &&
                     back[k].block_distance == trials[k].block_distance &&
                     back[k].ood_distance == trials[k].ood_distance);
}

/// Reads an int knob of a trial config without ConfigNode (which would record the read); nullopt if absent or odd.
std::optional<int64_t> knob(const YAML::Node& root, const char* section, const char* key)
{
  try
  {
    const YAML::Node v = root[section][key];
    if (v && v.IsScalar())
      return v.as<int64_t>();
  }
  catch (const std::exception&)
  {
  }
  return std::nullopt;
}

/// Generation time grows with these knobs (the validated ranges allow 1e7 candidates, 1e9 attempts): inputs above
/// a few times the shipped values would only be timeouts, so the YAML path skips them. Paths into /dev or /proc
/// (`train_layouts: /dev/stdin`) could block.
bool cheapToGenerate(const std::string& text)
{
  if (text.find("/dev") != std::string::npos || text.find("/proc") != std::string::npos)
    return false;
  YAML::Node root;
  try
  {
    root = YAML::Load(text);
  }
  catch (const std::exception&)
  {
    return true;  // the loader refuses it before generating anything
  }
  if (!root.IsMap())
    return true;
  const struct
  {
    const char* section;
    const char* key;
    int64_t max;
  } caps[] = {{"trials", "candidates", 1000},      {"trials", "layouts_per_group", 20},
              {"trials", "trials_per_layout", 20}, {"trials", "goal_attempts", 100},
              {"trials", "max_dmin", 16},          {"generator", "max_attempts", 100000},
              {"generator", "interior", 8}};
  for (const auto& c : caps)
    if (const auto v = knob(root, c.section, c.key); v && *v > c.max)
      return false;
  return true;
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size)
{
  static const std::string train_path = pldm_fuzz::writeTemp("train_5.yaml", kTrainLayouts);
  (void)train_path;
  const std::string text(reinterpret_cast<const char*>(data), size);

  // trialsFromJson on the parsed JSON (the `trials` list of a trials file, or the whole document).
  const nlohmann::json j = nlohmann::json::parse(text, nullptr, /*allow_exceptions=*/false);
  if (!j.is_discarded())
    for (const nlohmann::json* list : {&j, j.is_object() && j.contains("trials") ? &j.at("trials") : nullptr})
    {
      if (!list)
        continue;
      std::vector<MazeTrial> trials;
      if (pldm_fuzz::accepts<std::invalid_argument>([&] { trials = pldm::env::trialsFromJson(*list); }))
        checkTrials(trials);
    }

  // A trials JSON file.
  const std::string json_path = pldm_fuzz::writeTemp("trials.json", data, size);
  std::optional<pldm::env::MazeTrialSet> set;
  pldm_fuzz::accepts<ConfigError>([&] { set.emplace(pldm::env::loadTrialSet(json_path)); });
  if (set)
  {
    PLDM_FUZZ_EXPECT(!set->trials.empty());
    checkTrials(set->trials);
    // What pldm_maze_trials would write from it loads back as the same trials.
    const std::string copy = pldm_fuzz::writeTemp("copy.json", pldm::env::trialSetToJson(*set).dump());
    PLDM_FUZZ_EXPECT(pldm::env::loadTrialSet(copy).trials.size() == set->trials.size());
  }

  // A trial config (generated).
  if (cheapToGenerate(text))
  {
    const std::string yaml_path = pldm_fuzz::writeTemp("trials.yaml", data, size);
    set.reset();
    pldm_fuzz::accepts2<ConfigError, LayoutError>([&] { set.emplace(pldm::env::loadTrialSet(yaml_path)); });
    if (set)
    {
      PLDM_FUZZ_EXPECT(set->mode == "ood" || set->mode == "heldout");
      checkTrials(set->trials);
    }
  }
  return 0;
}
