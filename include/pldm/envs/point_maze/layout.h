#pragma once
/// @file layout.h
/// Diverse-PointMaze layouts (docs/reference_implementation.md sections 5.2, 5.3, 5.9): parsing, validation, the reference's random
/// generator, the D_min edit distance and the OOD / held-out trial generators. Pure C++ (no MuJoCo), so that tools
/// and tests can use layouts without a simulator.
///
/// A layout is a grid of cells, '#' = wall, 'O' = open, row index i and column index j. Its "key" is the reference's
/// string form: rows joined by a backslash, e.g. `######\##OOO#\...` for the 6x6 grid with the wall border. The
/// "compact" form lists only the interior rows joined by '/', e.g. `####/#OOO/OO#O/#O#O` (as in section 5.3); a
/// layout with one interior row has no compact string of its own (compact() gives its key).

#include "pldm/common/error.h"
#include "pldm/common/config.h"
#include "pldm/common/rng.h"

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

namespace pldm
{
namespace env
{
/// Thrown for a malformed or invalid layout (bad characters, ragged rows, open border, disconnected cells).
using LayoutError = Error<struct LayoutErrorTag, std::invalid_argument>;

/// A grid cell (i = row of the layout string, j = column).
struct Cell
{
  int i = 0;
  int j = 0;
  bool operator==(const Cell& o) const { return i == o.i && j == o.j; }
};

/// A validated maze layout: rectangular, only '#' and 'O', a closed wall border, >= 1 open cell, 4-connected.
class MazeLayout
{
public:
  /// Parses a key (`######\#OOO##\...`, border included) or a compact interior string (`####/#OOO/...`, the wall
  /// border is added). Throws LayoutError naming the problem and the offending row/column.
  static MazeLayout parse(const std::string& text);
  /// Builds from rows (border included). `require_connected = false` is only for the generator's rejection loop.
  static MazeLayout fromRows(const std::vector<std::string>& rows, bool require_connected = true);

  int rows() const { return rows_; }
  int cols() const { return cols_; }
  bool isWall(int i, int j) const { return cells_[static_cast<size_t>(i) * cols_ + j] == '#'; }
  bool isOpen(int i, int j) const { return !isWall(i, j); }
  /// True iff (i, j) is inside the grid.
  bool inside(int i, int j) const { return i >= 0 && j >= 0 && i < rows_ && j < cols_; }
  /// Open cells in row-major order.
  std::vector<Cell> openCells() const;
  int numOpen() const;
  /// The reference's key string (rows joined by '\').
  std::string key() const;
  /// Interior rows joined by '/' (border omitted). A layout with a single interior row has no '/' to tell its
  /// interior from a (too short) key, so its compact() is its key(): parse(compact()) always gives the layout back.
  std::string compact() const;
  /// Row `i` as a string.
  std::string row(int i) const { return std::string(cells_.begin() + i * cols_, cells_.begin() + (i + 1) * cols_); }

  /// BFS distance (4-neighbour moves between open cells) from `from` to every cell; -1 for walls and unreachable.
  std::vector<int> bfsDistances(const Cell& from) const;
  /// BFS distance between two open cells (-1 if unreachable).
  int blockDistance(const Cell& a, const Cell& b) const;
  /// True iff every open cell is reachable from every other.
  bool connected() const;
  /// An open cell the first open cell cannot reach (nullopt when every open cell is reachable, or there is none).
  std::optional<Cell> unreachableCell() const;
  /// Longest shortest path between two open cells (the reference's `max_path_len` test uses < 8).
  int longestShortestPath() const;

  bool operator==(const MazeLayout& o) const { return key() == o.key(); }

private:
  int rows_ = 0, cols_ = 0;
  std::vector<char> cells_;
};

/// Levenshtein distance between the two layouts' key strings (the reference's `editdistance.eval(key_a, key_b)`).
int editDistance(const MazeLayout& a, const MazeLayout& b);
/// D_min: the smallest editDistance from `layout` to any of `train` (section 5.9). Throws if `train` is empty.
int minEditDistance(const MazeLayout& layout, const std::vector<MazeLayout>& train);

/// Knobs of the reference generator (`MapGenerator.generate_diverse_maps`, section 5.2). Defaults are the paper's.
struct LayoutGeneratorConfig
{
  int interior = 4;               ///< interior side; the key adds a 1-cell wall border (6x6)
  double open_probability = 0.5;  ///< each interior cell starts open with this probability
  int crowding_passes = 2;        ///< passes of "an open cell with > max_open_neighbours open 8-neighbours -> wall"
  int max_open_neighbours = 6;
  double min_open_fraction = 0.5;   ///< accepted open share of the interior cells (inclusive): 8..12 of 16
  double max_open_fraction = 0.75;
  int max_path_len = 8;           ///< accepted iff the longest shortest path is < max_path_len (i.e. <= 7)
  int max_attempts = 1000000;     ///< rejection-loop budget per layout (a clear error instead of an endless loop)

  static LayoutGeneratorConfig fromConfig(const ConfigNode& node);
  nlohmann::json toJson() const;
};

/// Draws one layout satisfying every constraint of `cfg` that is not in `exclude` (matched by key).
MazeLayout generateLayout(const LayoutGeneratorConfig& cfg, Rng& rng, const std::vector<MazeLayout>& exclude = {});
/// Draws `n` distinct layouts (none in `exclude`).
std::vector<MazeLayout> generateLayouts(const LayoutGeneratorConfig& cfg, int n, Rng& rng,
                                        const std::vector<MazeLayout>& exclude = {});

/// Reads a layout file (config/point_maze/layouts/*.yaml: a `layouts` list of key or compact strings, plus free
/// `name` / `source` / `description` fields). Throws ConfigError / LayoutError naming the file and entry.
std::vector<MazeLayout> loadLayoutFile(const std::string& path);

// ------------------------------------------------------------------------------------------------------------
// Coordinates. The d4rl point mass has its body at world (1.2, 1.2) while wall cell (i, j) is centred at world
// (i + 1, j + 1) (docs/reference_implementation.md sections 5.1, 9.18). The state is qpos = world - 1.2, so cell (i, j) spans qpos
// [i - 0.7, i + 0.3] x [j - 0.7, j + 0.3] with its true centre at (i - 0.2, j - 0.2). d4rl's reset places the agent
// at qpos = (i, j) + U(-0.1, 0.1), i.e. 0.2 off the true centre; we keep that faithfully.

/// Offset between the agent body origin and the wall grid's origin (world = qpos + kBodyOffset).
constexpr double kBodyOffset = 1.2;
/// qpos of the true centre of cell (i, j).
Eigen::Vector2d cellCentre(const Cell& c);
/// The cell containing qpos `q` (by the true 1.0 grid; may be outside the layout).
Cell cellOf(const Eigen::Vector2d& q);

// ------------------------------------------------------------------------------------------------------------
/// One planning trial: start state (qpos, qvel = 0) and goal qpos on a layout.
struct MazeTrial
{
  std::string layout;       ///< key string
  Eigen::Vector2d start{0, 0};
  Eigen::Vector2d goal{0, 0};
  int block_distance = 0;   ///< BFS cell distance start cell -> goal cell
  int ood_distance = 0;     ///< D_min of the layout against the training set (0 for training layouts)
  std::string group;        ///< e.g. "train", "dmin_3", "heldout"
};

/// Knobs of the trial generators.
struct TrialGeneratorConfig
{
  int candidates = 1000;        ///< OOD: candidate layouts drawn with the generator (reference 1000)
  int min_dmin = 1;             ///< OOD groups D_min = min_dmin .. max_dmin
  int max_dmin = 8;
  int layouts_per_group = 5;    ///< reference 5
  int trials_per_layout = 4;    ///< reference 4 (the paper says 5)
  int min_block_distance = 5;   ///< goal cell at least this many BFS steps from the start cell (reference 5)
  int goal_attempts = 10;       ///< reference: 10 tries, then whatever was sampled
  bool include_train = true;    ///< also emit the "train" group (the training layouts, D_min = 0)
  double goal_margin = 0.25;    ///< goal uniform in the goal cell shrunk by this fraction of a cell on each side

  static TrialGeneratorConfig fromConfig(const ConfigNode& node);
  nlohmann::json toJson() const;
};

/// The OOD protocol (section 5.9): groups of layouts at D_min = min_dmin..max_dmin from `train`, start = centre of
/// a random open cell, goal in a cell >= min_block_distance away. Throws if a group cannot be filled from the
/// candidates (the message names the D_min value and how many were found).
std::vector<MazeTrial> generateOodTrials(const std::vector<MazeLayout>& train, const TrialGeneratorConfig& cfg,
                                         const LayoutGeneratorConfig& gen, Rng& rng);
/// Held-out protocol: `trials_per_layout` trials on each of `layouts` (start and goal as in the OOD protocol).
std::vector<MazeTrial> generateTrials(const std::vector<MazeLayout>& layouts, const std::vector<MazeLayout>& train,
                                      const TrialGeneratorConfig& cfg, const std::string& group, Rng& rng);

nlohmann::json trialsToJson(const std::vector<MazeTrial>& trials);
std::vector<MazeTrial> trialsFromJson(const nlohmann::json& j);

}  // namespace env
}  // namespace pldm
