#pragma once
// A tiny state-only dataset for the baselines' tests: trajectories of a point on a plane, state = position, action =
// the displacement to the next row (the last row's action repeats the one before).

#include "pldm/methods/gcrl/method.h"
#include "pldm/train/data_source.h"

#include <torch/torch.h>

#include <cmath>
#include <vector>

namespace pldm
{
namespace test
{
class ToyFrames : public train::FrameSource
{
public:
  /// `n` trajectories of `len` rows; trajectory t walks in direction t * 0.7 rad with steps of 0.1.
  ToyFrames(int n = 4, int len = 10)
  {
    for (int t = 0; t < n; ++t)
    {
      const double dx = 0.1 * std::cos(0.7 * t), dy = 0.1 * std::sin(0.7 * t);
      for (int i = 0; i < len; ++i)
      {
        states_.push_back(static_cast<float>(i * dx));
        states_.push_back(static_cast<float>(i * dy));
        actions_.push_back(static_cast<float>(dx));
        actions_.push_back(static_cast<float>(dy));
      }
      starts_.push_back(starts_.back() + len);
    }
  }
  const std::vector<int64_t>& trajectoryStarts() const override { return starts_; }
  void frames(const std::vector<int64_t>& rows, const torch::Device& device, bool, torch::Tensor& obs,
              torch::Tensor& proprio) override
  {
    obs = torch::Tensor();
    proprio = gather(states_, rows).to(device);
  }
  torch::Tensor actions(const std::vector<int64_t>& rows) const override { return gather(actions_, rows); }
  int channels() const override { return 0; }
  int imageSize() const override { return 0; }
  int proprioDim() const override { return 2; }
  int actionDim() const override { return 2; }

  static methods::GcShapes shapes() { return {0, 0, 2, 2}; }

private:
  static torch::Tensor gather(const std::vector<float>& v, const std::vector<int64_t>& rows)
  {
    auto out = torch::empty({static_cast<int64_t>(rows.size()), 2});
    for (size_t i = 0; i < rows.size(); ++i)
      for (int k = 0; k < 2; ++k)
        out[static_cast<int64_t>(i)][k] = v[2 * static_cast<size_t>(rows[i]) + k];
    return out;
  }
  std::vector<int64_t> starts_{0};
  std::vector<float> states_, actions_;
};

}  // namespace test
}  // namespace pldm
