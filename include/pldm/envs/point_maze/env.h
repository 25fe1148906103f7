#pragma once
/// @file env.h
/// Diverse PointMaze on MuJoCo 2.2 (docs/reference_implementation.md section 5): the d4rl point-maze MJCF generated from a layout,
/// the batched environment, and MuJoCo's own renderer in a headless OSMesa context. Lives in the `pldm_mujoco`
/// library so that `pldm_core` stays free of MuJoCo and OpenGL.
///
/// State of one environment: (qpos_x, qpos_y, qvel_x, qvel_y); world position = qpos + 1.2 (see layout.h).
/// Action: motor controls in [-1, 1]^2 (gear 100), repeated `action_repeat` physics steps per agent step.

#include "pldm/common/error.h"
#include "pldm/common/config.h"
#include "pldm/common/params.h"
#include "pldm/common/rng.h"
#include "pldm/env/env.h"
#include "pldm/envs/point_maze/layout.h"
#include "pldm/envs/point_maze/render.h"

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include <map>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

struct mjModel_;
struct mjData_;

namespace pldm
{
namespace env
{
/// Raised when MuJoCo or the OSMesa GL library is missing or unusable at run time (message says what to install).
using RenderError = Error<struct RenderErrorTag>;

/// d4rl point-maze physics (maze_model.py : point_maze, MazeEnv.step). Defaults are d4rl's; every knob is bounded.
struct PointMazePhysics
{
  PointMazePhysics() { params().defaults(*this); }
  // Declared, with defaults, ranges and docs, in params().
  double timestep;
  double damping;
  double gear;
  double agent_radius;
  double max_velocity;
  int action_repeat;
  double success_distance;
  int max_steps;

  static const Params<PointMazePhysics>& params();

  static PointMazePhysics fromConfig(const ConfigNode& node);
  nlohmann::json toJson() const;
  static PointMazePhysics fromJson(const nlohmann::json& j);
};

/// The MJCF text of the d4rl point maze for `layout`: one 1x1x0.4 box per '#' at world (i + 1, j + 1), the agent
/// body at world (1.2, 1.2) with two slide joints, ground plane, materials, headlight; offscreen buffer sized for
/// the crop of `cam`, with its MSAA sample count. Unless `d4rl_visuals`, d4rl's 800 px skybox and 2048 px shadow map
/// are left out: neither is visible from the top-down camera under the shadowless headlight, and together they cost
/// seconds per model and context on llvmpipe (test/maze checks that the frame is byte-identical).
std::string pointMazeMjcf(const MazeLayout& layout, const PointMazePhysics& physics = {},
                          const MazeCameraConfig& cam = {}, bool d4rl_visuals = false);

/// Throws RenderError if the MuJoCo library loaded at run time is not the version the headers describe.
void checkMujocoVersion();

/// A compiled MuJoCo model of one layout (owns mjModel). Non-copyable.
class PointMazeModel
{
public:
  /// Compiles pointMazeMjcf(layout, physics, cam, d4rl_visuals); throws std::runtime_error with MuJoCo's message.
  PointMazeModel(const MazeLayout& layout, const PointMazePhysics& physics, const MazeCameraConfig& cam,
                 bool d4rl_visuals = false);
  ~PointMazeModel();
  PointMazeModel(const PointMazeModel&) = delete;
  PointMazeModel& operator=(const PointMazeModel&) = delete;
  const mjModel_* model() const { return m_; }
  const MazeLayout& layout() const { return layout_; }
  const PointMazePhysics& physics() const { return physics_; }
  /// The camera distance the reference uses (mujoco_py: model.stat.extent), or the configured override.
  double cameraDistance() const;
  const MazeCameraConfig& camera() const { return cam_; }

private:
  MazeLayout layout_;
  PointMazePhysics physics_;
  MazeCameraConfig cam_;
  mjModel_* m_ = nullptr;
};

/// One agent step of the d4rl dynamics on `d`: for each of action_repeat sub-steps, clip qvel to +/-max_velocity,
/// set ctrl = action, mj_step. The action must already be validated.
void pointMazeStep(const PointMazeModel& model, mjData_* d, const double action[2]);

/// MuJoCo's renderer of one layout in its own headless OSMesa context (libOSMesa is loaded with dlopen, so a missing
/// library is a RenderError naming the package, not a loader failure; PLDM_OSMESA_LIBRARY overrides the file name).
/// llvmpipe renders in the calling thread unless LP_NUM_THREADS is already set (faster and deterministic).
class MujocoMazeRenderer
{
public:
  explicit MujocoMazeRenderer(std::shared_ptr<const PointMazeModel> model);
  ~MujocoMazeRenderer();
  MujocoMazeRenderer(const MujocoMazeRenderer&) = delete;
  MujocoMazeRenderer& operator=(const MujocoMazeRenderer&) = delete;

  /// Renders the crop (crop x crop, HWC RGB, row 0 = top) with the agent at qpos (qx, qy); `depth` may be null.
  void renderCrop(double qx, double qy, uint8_t* rgb, float* depth);
  /// Renders only crop pixels [x0, x0 + size) x [y0, y0 + size) (same frustum slice, same pixel grid), into
  /// size x size buffers: the sprite builder's renders cost a fraction of a full frame.
  void renderWindow(double qx, double qy, int x0, int y0, int size, uint8_t* rgb, float* depth);
  /// Renders the observation (CHW 3 x out x out): crop, then PIL-bilinear resize.
  void render(double qx, double qy, uint8_t* out);
  /// qpos that puts the agent outside the view (for background renders).
  static constexpr double kHiddenQpos = -30.0;

private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// Renders the agent sprite table with MuJoCo (on an open 4x4 layout, agent at the view centre, one render per
/// sub-pixel phase). Cached per camera config for the process.
std::shared_ptr<const MazeSprite> buildMazeSprite(const MazeCameraConfig& cam, const PointMazePhysics& physics = {});
/// Renders one layout's background (no agent) with MuJoCo and finalizes it for `cam`.
std::shared_ptr<const MazeBackground> buildMazeBackground(const PointMazeModel& model);

/// Which renderer an env uses for observations.
enum class MazeRenderBackend
{
  kFast,    ///< FastMazeRenderer (MuJoCo-rendered sprite + background; microseconds per frame)
  kMujoco,  ///< MuJoCo + OSMesa every frame (tens of milliseconds per frame; the ground truth)
};
MazeRenderBackend renderBackendFromString(const std::string& s);
std::string toString(MazeRenderBackend b);

/// Batched PointMaze: N environments, each on its own layout (one layout may be shared by all). Stepping is
/// deterministic; the seed drives only sampleStarts().
class PointMazeEnv : public Env
{
public:
  /// `layouts` has 1 entry (shared) or num_envs entries.
  PointMazeEnv(const std::vector<MazeLayout>& layouts, int num_envs, uint64_t seed, const PointMazePhysics& physics = {},
               const MazeCameraConfig& cam = {}, MazeRenderBackend backend = MazeRenderBackend::kFast);
  ~PointMazeEnv() override;

  std::string name() const override { return "point_maze"; }
  int numEnvs() const override { return num_envs_; }
  int stateDim() const override { return 4; }
  int actionDim() const override { return 2; }
  ObservationSpec observationSpec() const override { return {3, cam_.out, cam_.out}; }
  /// `states` rows are (qpos_x, qpos_y, qvel_x, qvel_y); positions must be finite, |qvel| <= max_velocity.
  void reset(const BatchMatrix& states) override;
  /// Rejects non-finite actions and any component outside [-1, 1] (d4rl would clip silently; callers that want
  /// clipping, such as a ROS command interface, clip explicitly) with std::invalid_argument.
  void step(const BatchMatrix& actions) override;
  const BatchMatrix& states() const override { return states_; }
  void render(uint8_t* out) const override;

  /// d4rl reset: a uniformly random open cell, qpos = (i, j) + U(-jitter, jitter), zero velocity.
  BatchMatrix sampleStarts(double jitter = 0.1);
  /// Replaces environment `k`'s layout (state is kept; call reset afterwards).
  void setLayout(int k, const MazeLayout& layout);
  const MazeLayout& layout(int k) const;
  /// True where ||qpos - goal|| < success_distance; `goals` is (numEnvs x 2).
  std::vector<bool> goalReached(const BatchMatrix& goals) const;
  /// Renders one observation for a given qpos on environment `k`'s layout (does not change the state).
  void renderAt(int k, double qx, double qy, uint8_t* out) const;
  const PointMazePhysics& physics() const { return physics_; }
  const MazeCameraConfig& camera() const { return cam_; }
  MazeRenderBackend backend() const { return backend_; }

private:
  struct Slot;
  Slot& slot(const MazeLayout& layout) const;
  void syncStates();

  int num_envs_;
  PointMazePhysics physics_;
  MazeCameraConfig cam_;
  MazeRenderBackend backend_;
  Rng rng_;
  mutable std::map<std::string, std::unique_ptr<Slot>> slots_;  // one compiled model (+ renderers) per layout
  std::vector<Slot*> env_slot_;
  std::vector<mjData_*> data_;
  BatchMatrix states_;
  mutable std::unique_ptr<FastMazeRenderer> fast_;
};

}  // namespace env
}  // namespace pldm
