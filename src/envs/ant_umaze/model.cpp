#include "pldm/envs/ant_umaze/model.h"

#include <fmt/format.h>
#include <mujoco/mujoco.h>

#include <cmath>
#include <cstring>
#include <stdexcept>

namespace pldm
{
namespace env
{
const std::array<const char*, kAntNu> kAntJointNames = {"hip_1", "ankle_1", "hip_2", "ankle_2",
                                                        "hip_3", "ankle_3", "hip_4", "ankle_4"};
const std::array<const char*, kAntNu> kAntActuatorNames = {"hip_4", "ankle_4", "hip_1", "ankle_1",
                                                           "hip_2", "ankle_2", "hip_3", "ankle_3"};
const std::array<int, kAntNu> kAntActuatorJoint = {6, 7, 0, 1, 2, 3, 4, 5};

// ------------------------------------------------------------------------------------------------------------
AntMaze AntMaze::uMaze()
{
  return fromRows({"#####", "#...#", "###.#", "#...#", "#####"});
}

AntMaze AntMaze::fromRows(const std::vector<std::string>& rows)
{
  if (rows.size() < 3 || rows.front().size() < 3)
    throw AntMazeError("ant maze: at least 3 x 3 cells are needed");
  bool any_free = false;
  for (size_t i = 0; i < rows.size(); ++i)
  {
    if (rows[i].size() != rows.front().size())
      throw AntMazeError(fmt::format("ant maze: row {} has {} cells, row 0 has {}", i, rows[i].size(), rows[0].size()));
    for (size_t j = 0; j < rows[i].size(); ++j)
    {
      const char c = rows[i][j];
      if (c != '#' && c != '.')
        throw AntMazeError(fmt::format("ant maze: cell ({}, {}) is '{}', not '#' or '.'", i, j, c));
      const bool border = i == 0 || j == 0 || i + 1 == rows.size() || j + 1 == rows[i].size();
      if (border && c != '#')
        throw AntMazeError(fmt::format("ant maze: border cell ({}, {}) must be a wall", i, j));
      any_free = any_free || c == '.';
    }
  }
  if (!any_free)
    throw AntMazeError("ant maze: no free cell");
  AntMaze m;
  m.rows_ = rows;
  return m;
}

std::vector<std::pair<int, int>> AntMaze::freeCells() const
{
  std::vector<std::pair<int, int>> out;
  for (int i = 0; i < rows(); ++i)
    for (int j = 0; j < cols(); ++j)
      if (!isWall(i, j))
        out.emplace_back(i, j);
  return out;
}

Eigen::Vector2d AntMaze::cellCentre(int i, int j)
{
  return {kAntMazeUnit * j - kAntMazeUnit, kAntMazeUnit * i - kAntMazeUnit};
}

std::pair<int, int> AntMaze::cellOf(double x, double y)
{
  const double half = 0.5 * kAntMazeUnit;
  return {static_cast<int>(std::floor((y + kAntMazeUnit + half) / kAntMazeUnit)),
          static_cast<int>(std::floor((x + kAntMazeUnit + half) / kAntMazeUnit))};
}

bool AntMaze::isClearPoint(double x, double y, double clearance) const
{
  if (!std::isfinite(x) || !std::isfinite(y))
    return false;
  const auto [ci, cj] = cellOf(x, y);
  if (!isFree(ci, cj))
    return false;
  // The nearest point of every wall box within one cell of the point.
  for (int i = ci - 1; i <= ci + 1; ++i)
    for (int j = cj - 1; j <= cj + 1; ++j)
    {
      if (i < 0 || j < 0 || i >= rows() || j >= cols() || !isWall(i, j))
        continue;
      const Eigen::Vector2d c = cellCentre(i, j);
      const double dx = std::max(0.0, std::abs(x - c.x()) - 0.5 * kAntMazeUnit);
      const double dy = std::max(0.0, std::abs(y - c.y()) - 0.5 * kAntMazeUnit);
      if (std::hypot(dx, dy) < clearance)
        return false;
    }
  return true;
}

// ------------------------------------------------------------------------------------------------------------
namespace
{
/// One leg of OGBench's ant: its direction in the torso frame, and its ankle's axis and range (degrees).
struct Leg
{
  const char* body;
  const char* geoms[3];  // aux, thigh, shin
  int sx, sy;
  int axis_x;            // the ankle axis is (axis_x, 1, 0)
  int lo, hi;
};

constexpr Leg kLegs[4] = {
    {"front_left_leg", {"aux_1_geom", "left_leg_geom", "left_ankle_geom"}, 1, 1, -1, 30, 70},
    {"front_right_leg", {"aux_2_geom", "right_leg_geom", "right_ankle_geom"}, -1, 1, 1, -70, -30},
    {"back_leg", {"aux_3_geom", "back_leg_geom", "third_ankle_geom"}, -1, -1, -1, -70, -30},
    {"right_back_leg", {"aux_4_geom", "rightback_leg_geom", "fourth_ankle_geom"}, 1, -1, 1, 30, 70},
};

std::string legXml(int k)
{
  const Leg& l = kLegs[k];
  const double hx = 0.2 * l.sx, hy = 0.2 * l.sy;  // hip point and thigh end, relative to their bodies
  const double fx = 0.4 * l.sx, fy = 0.4 * l.sy;  // shin end
  return fmt::format(R"(      <body name="{b}" pos="0 0 0">
        <geom name="{g0}" type="capsule" size="0.08" fromto="0 0 0 {hx} {hy} 0"/>
        <body name="aux_{n}" pos="{hx} {hy} 0">
          <joint name="hip_{n}" type="hinge" pos="0 0 0" axis="0 0 1" range="-30 30"/>
          <geom name="{g1}" type="capsule" size="0.08" fromto="0 0 0 {hx} {hy} 0"/>
          <body pos="{hx} {hy} 0">
            <joint name="ankle_{n}" type="hinge" pos="0 0 0" axis="{ax} 1 0" range="{lo} {hi}"/>
            <geom name="{g2}" type="capsule" size="0.08" fromto="0 0 0 {fx} {fy} 0"/>
          </body>
        </body>
      </body>
)",
                     fmt::arg("b", l.body), fmt::arg("g0", l.geoms[0]), fmt::arg("g1", l.geoms[1]),
                     fmt::arg("g2", l.geoms[2]), fmt::arg("n", k + 1), fmt::arg("hx", hx), fmt::arg("hy", hy),
                     fmt::arg("fx", fx), fmt::arg("fy", fy), fmt::arg("ax", l.axis_x), fmt::arg("lo", l.lo),
                     fmt::arg("hi", l.hi));
}

std::string floorXml(const AntMaze* maze)
{
  if (!maze)
    return "    <geom name=\"floor\" type=\"plane\" conaffinity=\"1\" pos=\"0 0 0\" size=\"40 40 0.2\" "
           "material=\"grid\"/>\n";
  // OGBench re-centres the floor on the maze (maze.py update_tree).
  const int w = maze->cols(), h = maze->rows();
  return fmt::format("    <geom name=\"floor\" type=\"plane\" conaffinity=\"1\" pos=\"{} {} 0\" size=\"{} {} 0.2\" "
                     "material=\"grid\"/>\n",
                     2 * (w - 3), 2 * (h - 3), 2 * w, 2 * h);
}

std::string wallsXml(const AntMaze* maze)
{
  std::string x;
  if (!maze)
    return x;
  const double half = 0.5 * kAntMazeUnit, zhalf = 0.25 * kAntMazeUnit;  // OGBench's maze_height 0.5 units
  for (int i = 0; i < maze->rows(); ++i)
    for (int j = 0; j < maze->cols(); ++j)
      if (maze->isWall(i, j))
      {
        const Eigen::Vector2d c = AntMaze::cellCentre(i, j);
        x += fmt::format("    <geom name=\"block_{}_{}\" type=\"box\" pos=\"{} {} {}\" size=\"{} {} {}\" contype=\"1\" "
                         "conaffinity=\"1\" material=\"wall\"/>\n",
                         i, j, c.x(), c.y(), zhalf, half, half, zhalf);
      }
  return x;
}

std::string actuatorsXml()
{
  std::string x;
  for (const char* j : kAntActuatorNames)
    x += fmt::format("    <motor joint=\"{}\" ctrllimited=\"true\" ctrlrange=\"-1 1\" gear=\"{}\"/>\n", j, kAntGear);
  return x;
}
}  // namespace

std::string antMjcf(const AntMaze* maze)
{
  std::string x = fmt::format(R"(<mujoco model="ant_umaze">
  <compiler inertiafromgeom="true" angle="degree" coordinate="local"/>
  <option timestep="{ts}" integrator="RK4"/>
  <default>
    <joint limited="true" armature="1" damping="1"/>
    <geom condim="3" conaffinity="0" margin="0.01" friction="1 0.5 0.5" solref="0.02 1" solimp="0.8 0.8 0.01"
          density="5" material="self"/>
  </default>
  <asset>
    <texture name="grid" type="2d" builtin="checker" rgb1=".08 .11 .16" rgb2=".15 .18 .25" width="300" height="300"/>
    <material name="grid" texture="grid" texrepeat="1 1" texuniform="true"/>
    <material name="self" rgba=".7 .5 .3 1"/>
    <material name="wall" rgba="1 1 1 1"/>
    <material name="target" rgba=".96 .26 .33 1"/>
  </asset>
  <worldbody>
    <light name="global" directional="true" cutoff="100" ambient=".2 .2 .2" exponent="1" diffuse="1 1 1"
           specular=".1 .1 .1" pos="0 0 1.3" dir="0 0 -1.3"/>
)",
                              fmt::arg("ts", kAntTimestep));
  x += floorXml(maze);
  x += wallsXml(maze);
  x += R"(    <body name="torso" pos="0 0 0.75">
      <camera name="back" pos="0 -2.5 5" xyaxes="1 0 0 0 2 1" mode="trackcom"/>
      <geom name="torso_geom" type="sphere" size="0.25" pos="0 0 0"/>
      <joint name="root" type="free" limited="false" pos="0 0 0" axis="0 0 1" margin="0.01" armature="0" damping="0"/>
)";
  for (int k = 0; k < 4; ++k)
    x += legXml(k);
  x += "    </body>\n  </worldbody>\n  <actuator>\n";
  x += actuatorsXml();
  x += "  </actuator>\n</mujoco>\n";
  return x;
}

// ------------------------------------------------------------------------------------------------------------
AntModel::AntModel(const AntMaze* maze) : has_maze_(maze != nullptr)
{
  if (mj_version() != mjVERSION_HEADER)
    throw std::runtime_error(fmt::format("MuJoCo library version {} does not match the headers pldm was built with "
                                         "({}); install libmujoco-dev 2.2.2 (scripts/install_deps.sh)",
                                         mj_version(), mjVERSION_HEADER));
  if (maze)
    maze_ = *maze;
  const std::string xml = antMjcf(maze);
  mjVFS vfs;
  mj_defaultVFS(&vfs);
  const char* name = "ant_umaze.xml";
  if (mj_makeEmptyFileVFS(&vfs, name, static_cast<int>(xml.size())) != 0)
    throw std::runtime_error("AntModel: MuJoCo VFS is full");
  std::memcpy(vfs.filedata[mj_findFileVFS(&vfs, name)], xml.data(), xml.size());
  char err[1024] = {0};
  m_ = mj_loadXML(name, &vfs, err, sizeof(err));
  mj_deleteVFS(&vfs);
  if (!m_)
    throw std::runtime_error(fmt::format("AntModel: MuJoCo rejected the ant MJCF: {}", err));
  if (m_->nq != kAntNq || m_->nv != kAntNv || m_->nu != kAntNu)
    throw std::logic_error(fmt::format("AntModel: nq {} nv {} nu {}, expected 15 14 8", m_->nq, m_->nv, m_->nu));
}

AntModel::~AntModel()
{
  if (m_)
    mj_deleteModel(m_);
}

void antSetState(const AntModel& model, mjData* d, const double* s)
{
  const mjModel* m = model.model();
  mj_resetData(m, d);
  std::memcpy(d->qpos, s, sizeof(double) * kAntNq);
  std::memcpy(d->qvel, s + kAntNq, sizeof(double) * kAntNv);
  mj_forward(m, d);
}

void antGetState(const mjData* d, double* s)
{
  std::memcpy(s, d->qpos, sizeof(double) * kAntNq);
  std::memcpy(s + kAntNq, d->qvel, sizeof(double) * kAntNv);
}

void antStep(const AntModel& model, mjData* d, const double* a)
{
  const mjModel* m = model.model();
  std::memcpy(d->ctrl, a, sizeof(double) * kAntNu);
  for (int k = 0; k < kAntFrameSkip; ++k)
    mj_step(m, d);
}

bool antHealthy(const double* s)
{
  for (int k = 0; k < kAntStateDim; ++k)
    if (!std::isfinite(s[k]))
      return false;
  return s[2] >= kAntHealthyZMin && s[2] <= kAntHealthyZMax;
}

}  // namespace env
}  // namespace pldm
