#pragma once
/// @file tasks.h
/// Two-Rooms evaluation tasks (the paper's protocol): seeded episodes of a
/// level, drawn up front from the eval seed so that they do not depend on the batch size.

#include "pldm/env/task_suite.h"
#include "pldm/envs/two_rooms/env.h"

#include <string>
#include <vector>

namespace pldm
{
namespace envs
{
/// What the Two-Rooms tasks are drawn from.
struct TwoRoomsTaskConfig
{
  int episodes = 100;
  std::string level = "medium";  ///< medium (opposite rooms) or easy
  int easy_span_steps = 16;
  uint64_t seed = 42;
  double success_distance = 1.41421356237;  ///< mean((p - g)^2) < 1, i.e. distance < sqrt(2) px
};

class TwoRoomsTasks : public env::TaskSuite
{
public:
  TwoRoomsTasks(const env::TwoRoomsGeometry& geometry, const TwoRoomsTaskConfig& config);
  std::string env() const override { return "two_rooms"; }
  int numTasks() const override { return static_cast<int>(tasks_.size()); }
  const env::Task& task(int k) const override { return tasks_.at(static_cast<size_t>(k)); }
  int actionDim() const override { return 2; }
  std::unique_ptr<env::EpisodeBatch> start(int first, int n) const override;
  double successDistance() const override { return cfg_.success_distance; }
  bool successAtStart() const override { return true; }

private:
  env::TwoRoomsGeometry geometry_;
  TwoRoomsTaskConfig cfg_;
  std::vector<env::Task> tasks_;
};

}  // namespace envs
}  // namespace pldm
