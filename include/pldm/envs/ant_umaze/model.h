#pragma once
/// @file model.h
/// Ant U-Maze's MuJoCo model (docs/envs/ant_umaze.md): OGBench's quadruped (ogbench/locomaze/assets/ant.xml) in
/// D4RL's U-maze (d4rl locomotion/maze_env.py, U_MAZE) with OGBench's 4 m cells (ogbench/locomaze/maze.py). The MJCF
/// is generated here from a table of legs and a grid of cells; the floor-only variant is the world the directional
/// expert learns to walk in (ogbench/online_locomotion).
///
/// State of one ant, 29 numbers: qpos (x, y, z, quaternion w x y z, then the 8 joint angles hip_1, ankle_1, ...,
/// hip_4, ankle_4) followed by qvel (world-frame linear velocity, body-frame angular velocity, the 8 joint
/// velocities). Action: 8 motor commands in [-1, 1] in actuator order (kAntActuatorNames), torque = 30 * command.

#include "pldm/common/error.h"

#include <Eigen/Core>

#include <array>
#include <string>
#include <utility>
#include <vector>

struct mjModel_;
struct mjData_;

namespace pldm
{
namespace env
{
/// Raised for a maze text that is not a closed grid of '#' and '.' cells.
using AntMazeError = Error<struct AntMazeErrorTag, std::invalid_argument>;

constexpr int kAntNq = 15;       ///< free joint (7) + 8 hinges
constexpr int kAntNv = 14;       ///< free joint (6) + 8 hinges
constexpr int kAntNu = 8;        ///< motors
constexpr int kAntStateDim = kAntNq + kAntNv;
constexpr int kAntFrameSkip = 5;           ///< physics steps (0.02 s, RK4) per agent step: 10 Hz
constexpr double kAntTimestep = 0.02;
constexpr double kAntGear = 30.0;
constexpr double kAntMazeUnit = 4.0;       ///< metres per maze cell
constexpr double kAntHealthyZMin = 0.2;    ///< torso height range of a healthy ant (Gymnasium's Ant)
constexpr double kAntHealthyZMax = 1.0;

/// The joints in qpos order (qpos[7 + k] is joint k).
extern const std::array<const char*, kAntNu> kAntJointNames;
/// The actuators in ctrl order: OGBench's file lists leg 4 first, so actuator k drives joint kAntActuatorJoint[k].
extern const std::array<const char*, kAntNu> kAntActuatorNames;
extern const std::array<int, kAntNu> kAntActuatorJoint;

/// A maze of square cells, '#' wall and '.' free; row i is y, column j is x.
class AntMaze
{
public:
  /// D4RL's U-maze: 5 x 5 with an outer wall, one turn, 7 free cells.
  static AntMaze uMaze();
  /// From rows of '#' and '.'; throws AntMazeError unless rectangular, walled on the border and with a free cell.
  static AntMaze fromRows(const std::vector<std::string>& rows);

  int rows() const { return static_cast<int>(rows_.size()); }
  int cols() const { return static_cast<int>(rows_.front().size()); }
  bool isWall(int i, int j) const { return rows_[static_cast<size_t>(i)][static_cast<size_t>(j)] == '#'; }
  /// In range and free.
  bool isFree(int i, int j) const { return i >= 0 && j >= 0 && i < rows() && j < cols() && !isWall(i, j); }
  /// Free cells in row-major order.
  std::vector<std::pair<int, int>> freeCells() const;
  const std::vector<std::string>& text() const { return rows_; }

  /// OGBench's convention (maze.py ij_to_xy): the centre of cell (i, j) is (4 j - 4, 4 i - 4).
  static Eigen::Vector2d cellCentre(int i, int j);
  /// The inverse (xy_to_ij): i = floor((y + 6) / 4), j = floor((x + 6) / 4).
  static std::pair<int, int> cellOf(double x, double y);
  /// True when the point is in a free cell at least `clearance` metres from every wall cell (a goal's check).
  bool isClearPoint(double x, double y, double clearance) const;

private:
  std::vector<std::string> rows_;
};

/// The MJCF text: the ant on a floor, with one 4 x 4 x 2 m box per wall cell of `maze` (null: the floor-only world,
/// a 80 x 80 m plane). Every geom's collision masks, solver settings and limits are explicit, so the text compiles
/// the same in MuJoCo 2.2 (autolimits off) and later.
std::string antMjcf(const AntMaze* maze);

/// A compiled ant model (owns mjModel). Non-copyable.
class AntModel
{
public:
  /// `maze` null: the floor-only world. Throws std::runtime_error with MuJoCo's message.
  explicit AntModel(const AntMaze* maze);
  ~AntModel();
  AntModel(const AntModel&) = delete;
  AntModel& operator=(const AntModel&) = delete;
  const mjModel_* model() const { return m_; }
  bool hasMaze() const { return has_maze_; }
  const AntMaze& maze() const { return maze_; }

private:
  mjModel_* m_ = nullptr;
  bool has_maze_ = false;
  AntMaze maze_ = AntMaze::uMaze();
};

/// Gymnasium's set_state: mj_resetData, write qpos and qvel (29 numbers), mj_forward.
void antSetState(const AntModel& model, mjData_* d, const double* state29);
/// Copies qpos and qvel (29 numbers) out of `d`.
void antGetState(const mjData_* d, double* state29);
/// One agent step: ctrl = `action` (8 values, already validated), then kAntFrameSkip calls of mj_step.
void antStep(const AntModel& model, mjData_* d, const double* action8);
/// Every number finite and the torso height in [0.2, 1.0].
bool antHealthy(const double* state29);

}  // namespace env
}  // namespace pldm
