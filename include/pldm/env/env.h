#pragma once
/// @file env.h
/// The batched environment interface. One call steps, or renders, every one of N environments, so that data
/// generation and MPC evaluation batch naturally. Ground-truth states are visible to the caller of an Env
/// (the evaluator, the simulator node); the planner sees only rendered observations.

#include <Eigen/Core>

#include <cstdint>
#include <string>

namespace pldm
{
namespace env
{
/// Row-major (N x D) matrix: row i is environment i.
using BatchMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

/// Shape of one observation image (channels-first, uint8).
struct ObservationSpec
{
  int channels = 0;
  int height = 0;
  int width = 0;
  int64_t size() const { return static_cast<int64_t>(channels) * height * width; }
};

/// A batch of N simulated robots of one kind.
class Env
{
public:
  virtual ~Env() = default;
  /// Short identifier, e.g. "two_rooms".
  virtual std::string name() const = 0;
  /// Number of environments stepped together.
  virtual int numEnvs() const = 0;
  /// Dimension of the ground-truth state of one environment.
  virtual int stateDim() const = 0;
  /// Dimension of one action.
  virtual int actionDim() const = 0;
  virtual ObservationSpec observationSpec() const = 0;
  /// Sets every environment's state; `states` is (numEnvs x stateDim). Throws std::invalid_argument on bad input.
  virtual void reset(const BatchMatrix& states) = 0;
  /// Applies one action per environment; `actions` is (numEnvs x actionDim). Non-finite actions are rejected.
  virtual void step(const BatchMatrix& actions) = 0;
  /// Current ground-truth states (numEnvs x stateDim).
  virtual const BatchMatrix& states() const = 0;
  /// Renders every environment into `out`, numEnvs consecutive observations of observationSpec().size() bytes.
  virtual void render(uint8_t* out) const = 0;
};

}  // namespace env
}  // namespace pldm
