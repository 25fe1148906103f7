#pragma once
/// @file env.h
/// The batched Ant U-Maze environment and the floor-only directional task its expert learns
/// (docs/envs/ant_umaze.md). Both step OGBench's ant at 10 Hz; every random draw comes from a per-environment
/// stream derived from (seed, environment index), so a batch of N is N independent, reproducible ants.

#include "pldm/common/rng.h"
#include "pldm/env/env.h"
#include "pldm/envs/ant_umaze/model.h"

#include <Eigen/Core>

#include <array>
#include <memory>
#include <string>
#include <vector>

namespace pldm
{
namespace env
{
/// Success radius of the ant (OGBench locomaze: ||xy - goal|| <= 0.5 after the step).
constexpr double kAntSuccessDistance = 0.5;

/// A cell's centre plus U(-1, 1) m per axis (OGBench's noise of a quarter cell), the x draw first.
Eigen::Vector2d noisyCellPoint(Rng& rng, int i, int j);
/// A normalised N(0, I2) draw: uniform on the circle.
Eigen::Vector2d randomUnitDirection(Rng& rng);

/// N ants in one maze. State rows are the 29-d observation (model.h); actions are N x 8 in [-1, 1].
class AntUMazeEnv : public Env
{
public:
  AntUMazeEnv(const AntMaze& maze, int num_envs, uint64_t seed);
  ~AntUMazeEnv() override;

  std::string name() const override { return "ant_umaze"; }
  int numEnvs() const override { return static_cast<int>(data_.size()); }
  int stateDim() const override { return kAntStateDim; }
  int actionDim() const override { return kAntNu; }
  /// No images: the ant's observation is its proprioceptive state.
  ObservationSpec observationSpec() const override { return {0, 0, 0}; }
  /// Gymnasium's set_state for every ant; rejects non-finite states with std::invalid_argument.
  void reset(const BatchMatrix& states) override;
  /// Rejects non-finite commands and commands outside [-1, 1] (callers that want clipping clip, as the data
  /// collector and the ROS command interface do) with std::invalid_argument.
  void step(const BatchMatrix& actions) override;
  const BatchMatrix& states() const override { return states_; }
  /// Throws std::logic_error: the ant has no image observation.
  void render(uint8_t* out) const override;

  /// Ant k's base reset (OGBench ant.py reset_model): qpos0 + U(-0.1, 0.1) on all 15 entries, qvel = 0.1 N(0, 1).
  void baseReset(int k);
  /// Moves ant k's torso to (x, y), keeping the rest of its state (Gymnasium's set_xy).
  void setXy(int k, double x, double y);
  /// OGBench's evaluation reset of ant k (maze.py reset): base reset, 5 uniform random actions, xy := goal, the goal
  /// observation recorded; a fresh base reset, xy := start. Returns the 29-d goal observation.
  Eigen::Matrix<double, 1, kAntStateDim> resetToTask(int k, const Eigen::Vector2d& start, const Eigen::Vector2d& goal);
  /// True where ||xy - goal|| <= 0.5; `goals` is N x 2.
  std::vector<bool> goalReached(const BatchMatrix& goals) const;
  /// Whether ant k is healthy (finite state, torso height in [0.2, 1.0]).
  bool healthy(int k) const;
  /// Ant k's random stream (the data collector draws its noise and directions from it).
  Rng& rng(int k) { return rngs_[static_cast<size_t>(k)]; }
  const AntModel& model() const { return *model_; }
  const AntMaze& maze() const { return model_->maze(); }
  /// MuJoCo warnings (contact or constraint buffers full, bad qacc) seen since construction, summed over ants.
  int warnings() const;

private:
  void syncState(int k);

  std::shared_ptr<const AntModel> model_;
  std::vector<mjData_*> data_;
  std::vector<Rng> rngs_;
  BatchMatrix states_;
};

/// OGBench's online-ant-xy task (online_locomotion/ant.py + wrappers.py GymXYWrapper): the ant alone on a floor,
/// rewarded for its displacement along a unit direction z that is redrawn every 100 steps and at reset; an episode
/// ends when the ant is unhealthy (terminated) or after 1000 steps (truncated). The policy's input is 29-d:
/// the state without x and y (27) followed by z.
class DirectionalAnt
{
public:
  static constexpr int kObsDim = kAntStateDim - 2 + 2;
  static constexpr int kResampleEvery = 100;
  static constexpr int kMaxSteps = 1000;

  struct Step
  {
    double reward = 0.0;
    bool terminated = false;  ///< unhealthy: the value target does not bootstrap
    bool truncated = false;   ///< the 1000-step limit: it does
  };

  explicit DirectionalAnt(uint64_t seed);
  ~DirectionalAnt();
  DirectionalAnt(const DirectionalAnt&) = delete;
  DirectionalAnt& operator=(const DirectionalAnt&) = delete;

  /// A base reset and a fresh direction.
  void reset();
  /// One 10 Hz step of an action in [-1, 1]^8 (clipped, as the policy's samples are).
  Step step(const double* action);
  /// The policy input: state[2:29] ++ z.
  void observation(float* out) const;
  const double* state() const { return state_.data(); }
  Eigen::Vector2d direction() const { return z_; }
  /// Sets the direction (a fixed-direction evaluation); it is still redrawn every 100 steps unless `hold`.
  void setDirection(const Eigen::Vector2d& z, bool hold);
  int steps() const { return steps_; }
  /// The task's stream (resets and directions); a resumable trainer saves and restores it.
  Rng& rng() { return rng_; }
  const Rng& rng() const { return rng_; }
  /// Everything the next step depends on (physics state with the solver's warm start, time, the episode's step
  /// count and direction), so that a resumed trainer continues the episode bit for bit; restore() puts it back.
  std::vector<double> snapshot() const;
  void restore(const std::vector<double>& snap);

private:
  void drawDirection();

  AntModel model_;
  mjData_* d_ = nullptr;
  Rng rng_;
  std::array<double, kAntStateDim> state_{};
  Eigen::Vector2d z_{1.0, 0.0};
  int steps_ = 0;
  bool hold_ = false;
};

/// The 27-d body of a policy input (state without x, y) followed by a direction: the expert's input layout, shared
/// by the directional task and the maze's data collector.
void directionalInput(const double* state29, const Eigen::Vector2d& z, float* out29);

}  // namespace env
}  // namespace pldm
