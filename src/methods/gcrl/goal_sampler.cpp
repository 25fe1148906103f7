#include "pldm/methods/gcrl/goal_sampler.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>
#include <utility>

namespace pldm
{
namespace methods
{
std::string GoalMix::check(const std::string& what) const
{
  const std::pair<const char*, double> probs[] = {
      {"p_curgoal", p_curgoal}, {"p_trajgoal", p_trajgoal}, {"p_randomgoal", p_randomgoal}};
  for (const auto& [name, p] : probs)
  {
    // Written as !(in range) so that NaN is rejected too.
    if (!(p >= 0.0 && p <= 1.0))
      return fmt::format("{}: {} = {:g} is outside [0, 1]", what, name, p);
  }
  const double sum = p_curgoal + p_trajgoal + p_randomgoal;
  if (std::abs(sum - 1.0) > 1e-6)
    return fmt::format("{}: p_curgoal + p_trajgoal + p_randomgoal = {:g}, must be 1", what, sum);
  return {};
}

GoalSampler::GoalSampler(std::vector<int64_t> starts) : starts_(std::move(starts))
{
  if (starts_.size() < 2)
    throw std::invalid_argument(
        fmt::format("GoalSampler: starts needs at least one trajectory and the row count, got {} entries",
                    starts_.size()));
  if (starts_.front() != 0)
    throw std::invalid_argument(fmt::format("GoalSampler: starts must begin at 0, got {}", starts_.front()));
  bool any_transition = false;
  for (size_t i = 1; i < starts_.size(); ++i)
  {
    if (starts_[i] <= starts_[i - 1])
      throw std::invalid_argument(fmt::format("GoalSampler: starts must be strictly increasing, got {} then {}",
                                              starts_[i - 1], starts_[i]));
    any_transition = any_transition || starts_[i] - starts_[i - 1] >= 2;
  }
  if (!any_transition)
    throw std::invalid_argument("GoalSampler: no trajectory has two rows, so no state has a successor");
  valid_.reserve(static_cast<size_t>(rows() - static_cast<int64_t>(starts_.size() - 1)));
  for (size_t i = 0; i + 1 < starts_.size(); ++i)
  {
    for (int64_t r = starts_[i]; r + 1 < starts_[i + 1]; ++r)
      valid_.push_back(r);
  }
}

int64_t GoalSampler::finalRow(int64_t r) const
{
  if (r < 0 || r >= rows())
    throw std::out_of_range(fmt::format("GoalSampler::finalRow: row {} is outside [0, {})", r, rows()));
  // r < rows() = starts_.back(), so a later start always exists.
  return *std::upper_bound(starts_.begin(), starts_.end(), r) - 1;
}

int64_t GoalSampler::sampleState(Rng& rng) const
{
  return valid_[static_cast<size_t>(rng.uniformInt(0, static_cast<int64_t>(valid_.size()) - 1))];
}

int64_t GoalSampler::sampleFuture(int64_t r, bool geom, double discount, Rng& rng) const
{
  const int64_t f = finalRow(r);
  if (geom)
  {
    const double u = rng.uniform();
    if (!(discount > 0.0) || u == 0.0)
      return std::min(r + 1, f);
    // discount >= 1 has no finite offset: every draw runs to the trajectory's end.
    if (discount >= 1.0)
      return f;
    // Inverse CDF: P(k >= n) = discount^(n-1) since 1 - u is uniform on (0, 1].
    const double k = std::max(1.0, std::ceil(std::log(1.0 - u) / std::log(discount)));
    // Compare in double before converting: a tiny 1 - u can give a k beyond int64.
    if (k >= static_cast<double>(f - r))
      return f;
    return r + static_cast<int64_t>(k);
  }
  // OGBench's rounding of a continuous uniform on [min(r + 1, f), f]: the two end rows get half the mass of the others.
  const double u = rng.uniform();
  const double lo = static_cast<double>(std::min(r + 1, f));
  const double hi = static_cast<double>(f);
  return static_cast<int64_t>(std::llround(lo * u + hi * (1.0 - u)));
}

int64_t GoalSampler::sampleGoal(int64_t r, const GoalMix& mix, double discount, Rng& rng) const
{
  if (mix.p_curgoal >= 1.0)
    return r;
  // One draw per statement, in OGBench's order, so that a seed gives the same goals on every compiler.
  const int64_t traj = sampleFuture(r, mix.geom_sample, discount, rng);
  const int64_t rand = sampleAny(rng);
  const double u1 = rng.uniform();
  int64_t goal = (u1 < mix.p_trajgoal / (1.0 - mix.p_curgoal)) ? traj : rand;
  const double u2 = rng.uniform();
  if (u2 < mix.p_curgoal)
    goal = r;
  return goal;
}

int64_t GoalSampler::ahead(int64_t r, int64_t k) const
{
  if (k < 0)
    throw std::invalid_argument(fmt::format("GoalSampler::ahead: k = {} must be >= 0", k));
  const int64_t f = finalRow(r);
  // Written as a comparison of distances so that a huge k cannot overflow r + k.
  return k >= f - r ? f : r + k;
}

}  // namespace methods
}  // namespace pldm
