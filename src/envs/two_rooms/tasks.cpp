#include "pldm/envs/two_rooms/tasks.h"

#include "pldm/common/rng.h"

namespace pldm
{
namespace envs
{
namespace
{
/// A batch of Two-Rooms episodes: the evaluation dynamics (slide collisions), seeded per batch.
class TwoRoomsBatch : public env::EpisodeBatch
{
public:
  TwoRoomsBatch(const env::TwoRoomsGeometry& g, const std::vector<env::Task>& tasks, int first, int n, uint64_t seed)
    : geometry_(g), env_(g, n, env::CollisionModel::kSlide, seed * 1000003ULL + static_cast<uint64_t>(first)),
      goals_(n, 2)
  {
    env::BatchMatrix starts(n, 2);
    for (int i = 0; i < n; ++i)
    {
      const auto& t = tasks[static_cast<size_t>(first + i)];
      starts.row(i) << t.start[0], t.start[1];
      goals_.row(i) << t.goal[0], t.goal[1];
    }
    env_.reset(starts);
  }
  int size() const override { return env_.numEnvs(); }
  void goals(env::ObservationBatch& out) override
  {
    // The same rendering with the dot at the goal.
    env::TwoRoomsEnv goal_env(geometry_, size(), env::CollisionModel::kSlide, 0);
    goal_env.reset(goals_);
    prepare(out);
    goal_env.render(out.pixels.data());
  }
  void observe(env::ObservationBatch& out) override
  {
    prepare(out);
    env_.render(out.pixels.data());
  }
  void step(const env::BatchMatrix& actions) override { env_.step(actions); }
  std::array<double, 2> position(int i) const override { return {env_.states()(i, 0), env_.states()(i, 1)}; }
  double goalDistance(int i) const override { return (env_.states().row(i) - goals_.row(i)).norm(); }

private:
  void prepare(env::ObservationBatch& out) const
  {
    out.image = env_.observationSpec();
    out.proprio_dim = 0;
    out.resize(size());
  }

  env::TwoRoomsGeometry geometry_;
  env::TwoRoomsEnv env_;
  env::BatchMatrix goals_;
};
}  // namespace

TwoRoomsTasks::TwoRoomsTasks(const env::TwoRoomsGeometry& geometry, const TwoRoomsTaskConfig& config)
  : geometry_(geometry), cfg_(config)
{
  Rng rng(cfg_.seed);
  for (int e = 0; e < cfg_.episodes; ++e)
  {
    const auto spec = env::sampleEpisode(geometry_, cfg_.level, rng, cfg_.easy_span_steps);
    env::Task t;
    t.start = {spec.start.x(), spec.start.y()};
    t.goal = {spec.goal.x(), spec.goal.y()};
    tasks_.push_back(t);
  }
}

std::unique_ptr<env::EpisodeBatch> TwoRoomsTasks::start(int first, int n) const
{
  return std::make_unique<TwoRoomsBatch>(geometry_, tasks_, first, n, cfg_.seed);
}

}  // namespace envs
}  // namespace pldm
