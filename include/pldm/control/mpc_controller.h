#pragma once
/// @file mpc_controller.h
/// A thread-safe controller for one robot: a loaded checkpoint of any registered method and a goal or avoid target.
/// The ROS-free logic behind the `pldm_controller` node. A world-model checkpoint (PLDM) is planned through with
/// MPPI here, with avoidance, latent distances, the probe's paths and live planner knobs; any other method's
/// checkpoint runs as its agent (methods/registry.h), one observation per tick, to goals only.
/// The environment-specific part (observation format, units, commands) is the checkpoint's MpcEnv (mpc_env.h):
/// checkpoints of every registered environment run, and a load may switch between them.
///
/// Threading: tick() may run on one thread while every other call runs on others. loadCheckpoint() builds the new
/// model outside any lock the control tick takes and then swaps a pointer, so a tick in progress finishes with the
/// old model and the next one uses the new one; the goal carries over (it is re-encoded by the new model). The
/// header is deliberately torch-free, so adapters that include it compile quickly.

#include "pldm/common/params.h"
#include "pldm/plan/mpc_env.h"
#include "pldm/plan/mppi_config.h"

#include <array>
#include <cstdint>
#include <limits>
#include <memory>
#include <mutex>
#include <optional>
#include <set>
#include <string>
#include <vector>

namespace pldm
{
namespace control
{
// The planner's types, which the controller's settings and outputs are made of.
using plan::MpcEnv;
using plan::MpcUnits;
using plan::MppiConfig;

/// Controller tunables, declared once in params(): each row is also the node's ROS parameter and, if live, its
/// dynamic_reconfigure field (cfg/Controller.cfg), under the same name. updateSettings() applies them at run time.
struct MpcSettings
{
  MpcSettings() { params().defaults(*this); }
  /// The planner's settings. Its knobs num_samples, lambda, noise_sigma, warm_start and seed are rows of params();
  /// its other fields (and costs) are the base they override, unless planner_config names a file.
  MppiConfig planner;
  int horizon;                ///< planning horizon in steps; the planner's max_horizon (the controller has no budget)
  int replan_every;           ///< ticks between re-plans; the plan's next action is executed in between
  double uncertainty_weight;  ///< weight of the planner's `uncertainty` cost term (> 0 adds one if there is none)
  double goal_tolerance_m;    ///< goal reached when the probe puts the robot this close (m); 0 = the env's success
                              ///< distance (Two-Rooms sqrt(2) px, the maze 0.5 m). ROS name: goal_tolerance
  double latent_tolerance;    ///< without a probe: goal reached when the latent goal cost falls below this
  int visualize_samples;      ///< sampled rollouts decoded through the probe per re-plan (0 = none)
  std::string planner_config;  ///< optional YAML whose `planner:` section replaces `planner` as the base
  bool checkpoint_planner;     ///< plan with the planner a checkpoint recommends (its `recommended.planner`)
  /// The knobs set on purpose (ROS parameters given, reconfigured ones). Over a base other than `planner` (the
  /// planner_config file, a checkpoint's recommended planner) only these apply; the others keep the base's values.
  std::set<std::string> overrides;
  MpcUnits units;              ///< Two-Rooms scales, read when a checkpoint is loaded (not a knob)

  static const Params<MpcSettings>& params();
  /// Empty if every knob is in range, planner_config exists and the units are positive; else the first problem,
  /// naming the knob.
  std::string check() const;
};

/// The planner settings a controller with `s` plans with, for a checkpoint that recommends `recommended` (null:
/// none). The base is planner_config's `planner:` section if set, else the recommended planner if
/// s.checkpoint_planner, else s.planner with every knob (max_horizon = horizon, the uncertainty term's weight).
/// Over the first two bases only the knobs in s.overrides apply. Throws ConfigError on a bad planner_config file.
MppiConfig plannerConfig(const MpcSettings& s, const MppiConfig* recommended = nullptr);
/// The same with planner_config's section already read (`file`; null: no planner_config).
MppiConfig mergePlannerConfig(const MpcSettings& s, const MppiConfig* file, const MppiConfig* recommended);

enum class MpcMode
{
  kIdle,
  kGoal,
  kAvoid,
};
std::string toString(MpcMode m);

/// Success flag and a message for people.
struct MpcResult
{
  bool success = false;
  std::string message;
};

/// What one control tick decided.
struct MpcOutput
{
  bool active = false;                     ///< false: no model, idle or an error; the command is zero
  std::vector<double> action;   ///< the next step's action, env units (Two-Rooms px; maze control); empty if inactive
  std::vector<double> command;  ///< the same as the robot's command (MpcEnv::actionToCommand); empty if inactive
  bool replanned = false;
  double replan_ms = 0.0;                  ///< encode + plan time of this tick's re-plan (0 if none)
  double latent_distance = std::numeric_limits<double>::quiet_NaN();  ///< mean squared latent error to the target
  double probe_distance_m = std::numeric_limits<double>::quiet_NaN();  ///< probe position to target, metres
  std::array<double, 2> probe_position{std::numeric_limits<double>::quiet_NaN(),
                                       std::numeric_limits<double>::quiet_NaN()};  ///< env units
  bool goal_reached = false;               ///< latched once per goal
  int64_t steps = 0;                       ///< ticks since the target was set
  int horizon = 0, samples = 0;
  std::vector<std::array<float, 2>> planned_path;  ///< nominal plan through the probe, env units (re-plan ticks)
  std::vector<std::vector<std::array<float, 2>>> sample_paths;  ///< sampled rollouts through the probe, env units
  std::string error;                       ///< why the tick could not control (empty otherwise)
};

/// The controller. Every method is safe to call from any thread.
class MpcController
{
public:
  /// Throws std::invalid_argument if `settings` fail check() or their planner settings are invalid.
  explicit MpcController(const MpcSettings& settings);
  ~MpcController();

  /// Loads `path` (and `probe.pt` beside it, if present). On any problem returns success = false and keeps the
  /// current model. `summary_json` receives the checkpoint's resolved config summary.
  MpcResult loadCheckpoint(const std::string& path, std::string* summary_json = nullptr);
  /// Sets a goal observation (the env's channels x H x W bytes, channels first) and, optionally, its true position
  /// in env units (for the probe distance and goal-reached test). Needs a loaded model; validates the size and
  /// contents. The goal is encoded at rest (zero proprio inputs), as the maze protocol does.
  /// `proprio`: the goal's proprio inputs (a state environment's goal state, which it needs); empty = at rest.
  MpcResult setGoal(const std::vector<uint8_t>& observation, const std::optional<std::array<double, 2>>& goal_px,
                    const std::vector<float>& proprio = {});
  /// Sets (or, with `update_only` in avoid mode, moves) the target to stay away from. Needs a world model: a
  /// policy cannot avoid.
  MpcResult setAvoid(const std::vector<uint8_t>& observation, const std::optional<std::array<double, 2>>& target_px,
                     bool update_only = false, const std::vector<float>& proprio = {});
  /// Back to idle (zero commands).
  void clearGoal();
  /// Applies new tunables from the next tick on, without rebuilding the planner (its warm start, targets and
  /// random streams are kept; a new seed takes effect at the next task). Rejects bad ones, keeping the old.
  MpcResult updateSettings(const MpcSettings& settings);
  MpcSettings settings() const;

  /// One control step from the current observation (channels first) and, for envs with proprio inputs (the maze:
  /// the velocity, m/s), those values.
  MpcOutput tick(const uint8_t* observation, size_t size, const std::vector<float>& proprio = {});

  bool loaded() const;
  bool hasProbe() const;
  std::string checkpointPath() const;
  /// The loaded checkpoint's method ("pldm", "gciql", ...); empty if none is loaded.
  std::string method() const;
  std::string summaryJson() const;
  MpcMode mode() const;
  /// The loaded checkpoint's environment conventions (null if none is loaded).
  std::shared_ptr<const MpcEnv> env() const;
  /// The planner settings in force for the loaded world model (its recommended planner, planner_config and the
  /// knobs merged); nullopt without one.
  std::optional<MppiConfig> plannerInForce() const;
  /// Bytes of one observation for the loaded model (0 if none).
  int64_t observationSize() const;

  struct Session;

private:
  struct Target
  {
    MpcMode mode = MpcMode::kIdle;
    std::vector<uint8_t> observation;
    std::vector<float> proprio;  ///< empty: at rest
    std::optional<std::array<double, 2>> position_px;
    uint64_t mode_version = 0;    ///< bumps when the task changes (planner warm start is dropped)
    uint64_t target_version = 0;  ///< bumps when the target observation changes
    int64_t steps = 0;
    bool reached = false;
  };
  MpcResult setTarget(MpcMode mode, const std::vector<uint8_t>& observation,
                      const std::optional<std::array<double, 2>>& position_px, bool update_only,
                      const std::vector<float>& proprio);
  std::string carriesOver(const Session& s) const;

  // tick()'s stages (mpc_controller.cpp). A tick reads a TickContext under mutex_, controls under the session's
  // mutex alone, and takes mutex_ again only to count the step and latch the goal.
  struct TickContext;
  TickContext snapshot() const;
  static bool checkInput(const TickContext& c, const uint8_t* observation, size_t size,
                         const std::vector<float>& proprio, MpcOutput* out);
  static void controlStep(const TickContext& c, const uint8_t* observation, const std::vector<float>& proprio,
                          MpcOutput* out);
  static void syncTarget(const TickContext& c);
  static void policyStep(const TickContext& c, const uint8_t* observation, const std::vector<float>& proprio,
                         MpcOutput* out);
  void checkGoalReached(const TickContext& c, MpcOutput* out);

  std::mutex load_mutex_;     // one checkpoint load at a time (never taken by tick)
  mutable std::mutex mutex_;  // guards everything below; never held while the model runs
  std::shared_ptr<Session> session_;
  MpcSettings settings_;
  std::shared_ptr<const MppiConfig> planner_file_;  // planner_config's planner: section (null: none), read when set
  std::shared_ptr<const MppiConfig> in_force_;  // the planner settings in force: settings_ and the session's, merged
  uint64_t settings_version_ = 1;
  Target target_;
};

}  // namespace control
}  // namespace pldm
