/// @file fuzz_config.cpp
/// Fuzzes YAML config parsing and the typed configs of the torch-free core library. Every refusal must be a
/// pldm::ConfigError (yaml-cpp's own exceptions, std::stod errors and the like must not leak out).
///
/// One document feeds every reader, each on the section it reads in the real files: the root as a Two-Rooms
/// dataset config (config/two_rooms/datasets/*.yaml), `loader:` (training configs), `geometry:`, `render:`
/// (maze dataset configs), `generator:` and `trials:` (config/point_maze/eval/*.yaml). Each reader is tried on
/// its own, so that one refusal does not hide the others; then checkNoUnknownKeys() on the whole document.

#include "fuzz_util.h"

#include "pldm/common/config.h"
#include "pldm/data/loader_config.h"
#include "pldm/envs/point_maze/layout.h"
#include "pldm/envs/point_maze/render.h"
#include "pldm/envs/two_rooms/env.h"
#include "pldm/envs/two_rooms/generator.h"

#include <optional>
#include <string>

namespace
{
using pldm::ConfigError;
using pldm::ConfigNode;

/// Runs one typed reader; a ConfigError is a refusal, anything else escapes.
template <class F>
void tryRead(F&& f)
{
  pldm_fuzz::accepts<ConfigError>(f);
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size)
{
  const std::string text(reinterpret_cast<const char*>(data), size);
  std::optional<ConfigNode> root;
  if (!pldm_fuzz::accepts<ConfigError>([&] { root.emplace(ConfigNode::loadString(text, "fuzz")); }))
    return 0;

  tryRead([&] {
    const auto c = pldm::data::LoaderConfig::fromConfig(root->child("loader"));
    PLDM_FUZZ_EXPECT(c.window >= 1 && c.batch_size >= 1);
    (void)c.toJson();
  });
  tryRead([&] {
    const auto c = pldm::data::TwoRoomsDatasetConfig::fromConfig(*root);
    PLDM_FUZZ_EXPECT(c.step_min < c.step_max);
    (void)c.numTrajectories();
    (void)c.toJson();
  });
  tryRead([&] { (void)pldm::env::TwoRoomsGeometry::fromConfig(root->child("geometry")).toJson(); });
  tryRead([&] { (void)pldm::env::MazeCameraConfig::fromConfig(root->child("render")).toJson(); });
  tryRead([&] {
    const auto c = pldm::env::LayoutGeneratorConfig::fromConfig(root->child("generator"));
    PLDM_FUZZ_EXPECT(c.min_open_fraction <= c.max_open_fraction);
    (void)c.toJson();
  });
  tryRead([&] {
    const auto c = pldm::env::TrialGeneratorConfig::fromConfig(root->child("trials"));
    PLDM_FUZZ_EXPECT(c.min_dmin <= c.max_dmin);
    (void)c.toJson();
  });
  // List sections (`costs: [{...}]` style) go through children().
  tryRead([&] {
    for (const ConfigNode& c : root->children("costs"))
      (void)c.getString("type", "");
  });
  tryRead([&] { root->checkNoUnknownKeys(); });
  return 0;
}
