/// @file fuzz_layout.cpp
/// Fuzzes the maze layout parser and layout files. MazeLayout::parse must refuse with pldm::env::LayoutError;
/// loadLayoutFile with pldm::ConfigError (YAML problems, unknown keys) or LayoutError (a bad entry), as layout.h
/// documents. An accepted layout must satisfy what MazeLayout promises (closed border, connected, round-trips
/// through key() and compact()).

#include "fuzz_util.h"

#include "pldm/common/config.h"
#include "pldm/envs/point_maze/layout.h"

#include <optional>
#include <string>

namespace
{
using pldm::ConfigError;
using pldm::env::LayoutError;
using pldm::env::MazeLayout;

void checkLayout(const MazeLayout& m)
{
  PLDM_FUZZ_EXPECT(m.rows() >= 3 && m.cols() >= 3);
  PLDM_FUZZ_EXPECT(m.numOpen() > 0 && m.connected());
  for (int i = 0; i < m.rows(); ++i)
    PLDM_FUZZ_EXPECT(m.isWall(i, 0) && m.isWall(i, m.cols() - 1));
  for (int j = 0; j < m.cols(); ++j)
    PLDM_FUZZ_EXPECT(m.isWall(0, j) && m.isWall(m.rows() - 1, j));
  // Both string forms parse back to the same layout (parse must accept what it printed).
  PLDM_FUZZ_EXPECT(MazeLayout::parse(m.key()) == m);
  PLDM_FUZZ_EXPECT(MazeLayout::parse(m.compact()) == m);
  const auto open = m.openCells();
  PLDM_FUZZ_EXPECT(static_cast<int>(open.size()) == m.numOpen());
  PLDM_FUZZ_EXPECT(m.blockDistance(open.front(), open.back()) >= 0);
  // All-pairs BFS is quadratic in the open cells: only on layouts of a plausible size, to keep runs fast.
  if (m.numOpen() <= 256)
    PLDM_FUZZ_EXPECT(m.longestShortestPath() >= 0);
  PLDM_FUZZ_EXPECT(pldm::env::editDistance(m, m) == 0);
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size)
{
  const std::string text(reinterpret_cast<const char*>(data), size);

  // The text as one layout string (key or compact form).
  std::optional<MazeLayout> m;
  pldm_fuzz::accepts<LayoutError>([&] { m.emplace(MazeLayout::parse(text)); });
  if (m)
    checkLayout(*m);

  // The text as a layout file (config/point_maze/layouts/*.yaml).
  const std::string path = pldm_fuzz::writeTemp("layouts.yaml", data, size);
  std::vector<MazeLayout> layouts;
  if (pldm_fuzz::accepts2<ConfigError, LayoutError>([&] { layouts = pldm::env::loadLayoutFile(path); }))
  {
    PLDM_FUZZ_EXPECT(!layouts.empty());
    for (const auto& l : layouts)
      checkLayout(l);
    (void)pldm::env::minEditDistance(layouts.front(), layouts);
  }
  return 0;
}
