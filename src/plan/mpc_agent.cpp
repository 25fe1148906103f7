#include "pldm/plan/mpc_agent.h"

#include "pldm/common/stopwatch.h"

#include <fmt/format.h>

#include <algorithm>
#include <stdexcept>

namespace pldm
{
namespace plan
{
MpcAgent::MpcAgent(std::string method, std::shared_ptr<StateEncoder> encoder, std::shared_ptr<Planner> planner,
                   const MpcAgentOptions& options)
  : method_(std::move(method)), encoder_(std::move(encoder)), planner_(std::move(planner)), opts_(options)
{
  if (!encoder_ || !planner_)
    throw std::invalid_argument("MpcAgent: null encoder or planner");
  if (opts_.replan_every < 1)
    throw std::invalid_argument(fmt::format("MpcAgent: replan_every = {} (need >= 1)", opts_.replan_every));
  if (opts_.max_horizon < 0)
    throw std::invalid_argument(fmt::format("MpcAgent: max_horizon = {} (need >= 0)", opts_.max_horizon));
}

void MpcAgent::reset(const std::vector<uint64_t>& episode_ids)
{
  encoder_->reset(episode_ids);
  planner_->reset(static_cast<int>(episode_ids.size()));
  planner_->seedStreams(episode_ids);
  have_plan_ = false;
  current_ = Plan();
}

void MpcAgent::setGoals(const agent::ObservationBatch& goals)
{
  torch::NoGradGuard ng;
  planner_->setGoal(encoder_->encodeGoals(goals));
}

void MpcAgent::setAvoidTargets(const agent::ObservationBatch& targets)
{
  torch::NoGradGuard ng;
  planner_->setGoal(torch::Tensor());
  planner_->setAvoid(encoder_->encodeGoals(targets));
}

env::BatchMatrix MpcAgent::act(const agent::ObservationBatch& obs, int step, int steps_left)
{
  torch::NoGradGuard ng;
  const auto t0 = SteadyClock::now();
  timing_ = agent::ActTiming();
  if (needsObservation(step))
  {
    const auto z = encoder_->encode(obs);
    timing_.encode_ms = msSince(t0);
    const int horizon = opts_.max_horizon > 0 ? std::min(steps_left, opts_.max_horizon) : steps_left;
    current_ = planner_->plan(z, horizon, have_plan_ ? step - plan_step_ : 0);
    have_plan_ = true;
    plan_step_ = step;
    timing_.planned = true;
  }
  const int64_t k = std::min<int64_t>(step - plan_step_, current_.actions.size(1) - 1);
  const auto a = current_.actions.select(1, k).to(torch::kDouble).contiguous();
  env::BatchMatrix out(a.size(0), a.size(1));
  std::copy_n(a.data_ptr<double>(), a.numel(), out.data());
  timing_.total_ms = msSince(t0);
  return out;
}

void MpcAgent::retain(const std::vector<int64_t>& rows)
{
  planner_->retain(rows);
  encoder_->retain(rows);
  if (current_.actions.defined())
  {
    const auto idx = torch::tensor(rows, torch::kLong);
    current_.actions = current_.actions.index_select(0, idx);
    if (current_.latents.defined())
      current_.latents = current_.latents.index_select(0, idx);
  }
}

std::vector<std::vector<std::array<float, 2>>> MpcAgent::plannedPaths() const
{
  if (!current_.latents.defined())
    return {};
  return encoder_->positions(current_.latents);
}

}  // namespace plan
}  // namespace pldm
