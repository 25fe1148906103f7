#include "pldm/envs/two_rooms/chase.h"

#include "pldm/common/rng.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <queue>

namespace pldm
{
namespace envs
{
using Vec2 = Eigen::Vector2d;

const Params<ChaseConfig>& ChaseConfig::params()
{
  using C = ChaseConfig;
  static const auto table =
      Params<C>()
          .add("task", &C::task, "chase", {"chase"}, "the chase: keep away from a pursuing chaser")
          .add("episodes", &C::episodes, 100, 1, 1000000, "seeded episodes")
          .add("max_steps", &C::max_steps, 100, 1, 100000, "steps per episode (the paper: 100)")
          .add("replan_every", &C::replan_every, 1, 1, 10000, "agent steps between re-plans")
          .add("seed", &C::seed, 42, 0, std::numeric_limits<int64_t>::max(), "the episodes' starts")
          .add("chaser_speed", &C::chaser_speed, 1.0, 0.0, 8.0,
               "px per step the chaser moves along its shortest path to the agent (the agent's own steps are up to "
               "about 2.45 px)")
          .add("catch_distance", &C::catch_distance, 1.4, 1e-6, 100.0,
               "px; the agent is caught (the episode fails) once the chaser is closer than this (the paper: 1.4)")
          .add("starts", &C::starts, "mixed", {"mixed", "same_room", "opposite_rooms"},
               "same_room: the chaser starts in the agent's room at a seeded distance; opposite_rooms: in the other "
               "room; mixed: even episodes the first, odd the second")
          .add("start_distance_min", &C::start_distance_min, 8.0, 0.0, 100.0,
               "px; the same-room start distance is uniform in [min, max]")
          .add("start_distance_max", &C::start_distance_max, 16.0, 0.0, 100.0, "px; see start_distance_min")
          .add("batch_envs", &C::batch_envs, 100, 1, 100000, "episodes run together")
          .add("record_paths", &C::record_paths, 8, 0, 100000,
               "episodes whose paths (the agent's and the chaser's) go into the report")
          .add("single_env_timing", &C::single_env_timing, 20, 0, 10000,
               "extra re-plans of one robot alone, the target re-encoded each time: the per-step latency a single "
               "robot (the ROS controller) sees");
  return table;
}

ChaseConfig ChaseConfig::fromConfig(const ConfigNode& n)
{
  auto c = params().make(n);
  if (c.start_distance_max < c.start_distance_min)
    n.fail("start_distance_max", fmt::format("= {} is below start_distance_min = {}", c.start_distance_max,
                                             c.start_distance_min));
  if (c.starts != "opposite_rooms" && c.start_distance_min <= c.catch_distance)
    n.fail("start_distance_min", fmt::format("= {} px would start episodes caught (catch_distance = {} px)",
                                             c.start_distance_min, c.catch_distance));
  return c;
}

nlohmann::json ChaseConfig::toJson() const
{
  return params().toJson(*this);
}

env::EvalProtocol ChaseConfig::protocol() const
{
  env::EvalProtocol p = env::commonProtocol(*this);
  p.single_env_timing = single_env_timing;
  return p;
}

// ---------------------------------------------------------------------------------------------------------------
namespace
{
constexpr int kDx[8] = {1, -1, 0, 0, 1, 1, -1, -1};
constexpr int kDy[8] = {0, 0, 1, -1, 1, -1, 1, -1};
}  // namespace

Pursuit::Pursuit(const env::TwoRoomsGeometry& g) : g_(g), size_(g.img_size)
{
  free_.assign(static_cast<size_t>(size_) * size_, 0);
  for (int y = 0; y < size_; ++y)
    for (int x = 0; x < size_; ++x)
    {
      const bool inside = x > g_.borderLow() && x < g_.borderHigh() && y > g_.borderLow() && y < g_.borderHigh();
      const bool in_slab = x >= g_.wallLeft() && x <= g_.wallRight();
      const bool in_door = y > g_.doorBottom() && y < g_.doorTop();
      free_[index(x, y)] = inside && (!in_slab || in_door) ? 1 : 0;
    }
  field_.assign(free_.size(), std::numeric_limits<double>::infinity());
}

bool Pursuit::sees(const Vec2& from, const Vec2& to) const
{
  // The dynamics' own collision test: a straight move from `from` to `to` would not be stopped.
  return (to - from).squaredNorm() < 1e-18 || !env::moveBlocked(g_, from, to - from);
}

std::vector<std::pair<int, double>> Pursuit::cellsSeenNear(const Vec2& p) const
{
  std::vector<std::pair<int, double>> out;
  const int cx = static_cast<int>(std::lround(p.x())), cy = static_cast<int>(std::lround(p.y()));
  for (int y = cy - 2; y <= cy + 2; ++y)
    for (int x = cx - 2; x <= cx + 2; ++x)
      if (x >= 0 && y >= 0 && x < size_ && y < size_ && freeCell(x, y) && sees(p, Vec2(x, y)))
        out.push_back({static_cast<int>(index(x, y)), (Vec2(x, y) - p).norm()});
  return out;
}

int Pursuit::nearestCell(const Vec2& p) const
{
  int best = -1;
  double best_d = std::numeric_limits<double>::infinity();
  for (const auto& [cell, d] : cellsSeenNear(p))
    if (d < best_d)
    {
      best_d = d;
      best = cell;
    }
  return best;
}

void Pursuit::computeField(const Vec2& agent)
{
  std::fill(field_.begin(), field_.end(), std::numeric_limits<double>::infinity());
  using Item = std::pair<double, int>;
  std::priority_queue<Item, std::vector<Item>, std::greater<Item>> open;
  for (const auto& [cell, d] : cellsSeenNear(agent))
  {
    field_[static_cast<size_t>(cell)] = d;
    open.push({d, cell});
  }
  while (!open.empty())
  {
    const auto [d, c] = open.top();
    open.pop();
    if (d > field_[static_cast<size_t>(c)])
      continue;
    const int x = c % size_, y = c / size_;
    for (int k = 0; k < 8; ++k)
    {
      const int nx = x + kDx[k], ny = y + kDy[k];
      if (nx < 0 || ny < 0 || nx >= size_ || ny >= size_ || !freeCell(nx, ny))
        continue;
      // A diagonal step must not cut a wall corner: the dynamics would stop it.
      if (k >= 4 && !sees(Vec2(x, y), Vec2(nx, ny)))
        continue;
      const double nd = d + (k < 4 ? 1.0 : std::sqrt(2.0));
      auto& f = field_[index(nx, ny)];
      if (nd < f)
      {
        f = nd;
        open.push({nd, static_cast<int>(index(nx, ny))});
      }
    }
  }
}

int Pursuit::downhill(int cell) const
{
  const int x = cell % size_, y = cell / size_;
  int next = cell;
  for (int k = 0; k < 8; ++k)
  {
    const int nx = x + kDx[k], ny = y + kDy[k];
    if (nx >= 0 && ny >= 0 && nx < size_ && ny < size_ && field_[index(nx, ny)] < field_[static_cast<size_t>(next)])
      next = static_cast<int>(index(nx, ny));
  }
  return next;
}

Vec2 Pursuit::waypoint(const Vec2& chaser, const Vec2& agent)
{
  computeField(agent);
  int cur = nearestCell(chaser);
  if (cur < 0)
    return agent;
  // Walk down the field and keep the farthest cell of the path still in straight sight ("string pulling").
  Vec2 target(cur % size_, cur / size_);
  for (int hop = 0; hop < 64; ++hop)
  {
    const int next = downhill(cur);
    if (next == cur)
      break;
    cur = next;
    const Vec2 c(cur % size_, cur / size_);
    if (!sees(chaser, c))
      break;
    target = c;
  }
  return target;
}

Vec2 Pursuit::move(const Vec2& chaser, const Vec2& agent, double speed)
{
  const double dist = (agent - chaser).norm();
  if (dist < 1e-12 || speed <= 0.0)
    return Vec2::Zero();
  const Vec2 target = sees(chaser, agent) ? agent : waypoint(chaser, agent);
  const Vec2 dir = target - chaser;
  const double len = dir.norm();
  return len < 1e-12 ? Vec2::Zero() : Vec2(dir / len * std::min(speed, dist));
}

// ---------------------------------------------------------------------------------------------------------------
namespace
{
/// A room's box for starts, kept 2 dot widths from its walls (as the goal-reaching tasks).
struct RoomBox
{
  double x0, x1, y0, y1;
  bool contains(const Vec2& p) const { return p.x() >= x0 && p.x() <= x1 && p.y() >= y0 && p.y() <= y1; }
};

RoomBox roomBox(const env::TwoRoomsGeometry& g, bool left)
{
  const double pad = 2.0 * g.dot_std;
  if (left)
    return {g.borderLow() + pad, g.wallLeft() - pad, g.borderLow() + pad, g.borderHigh() - pad};
  return {g.wallRight() + pad, g.borderHigh() - pad, g.borderLow() + pad, g.borderHigh() - pad};
}

Vec2 uniformIn(const RoomBox& b, Rng& rng)
{
  const double x = rng.uniform(b.x0, b.x1);
  const double y = rng.uniform(b.y0, b.y1);
  return {x, y};
}

/// Agent and chaser starts of one episode (every draw sequenced).
std::pair<Vec2, Vec2> drawStarts(const env::TwoRoomsGeometry& g, const ChaseConfig& c, bool same_room, Rng& rng)
{
  for (int attempt = 0; attempt < 1000; ++attempt)
  {
    const bool left = rng.uniform() < 0.5;
    const Vec2 agent = uniformIn(roomBox(g, left), rng);
    if (!same_room)
      return {agent, uniformIn(roomBox(g, !left), rng)};
    for (int k = 0; k < 100; ++k)
    {
      const double angle = rng.uniform(-M_PI, M_PI);
      const double d = rng.uniform(c.start_distance_min, c.start_distance_max);
      const Vec2 chaser = agent + d * Vec2(std::cos(angle), std::sin(angle));
      if (roomBox(g, left).contains(chaser))
        return {agent, chaser};
    }
  }
  throw ConfigError(fmt::format("chase: no same-room start {}-{} px apart fits in a room of this geometry",
                                c.start_distance_min, c.start_distance_max));
}

/// A batch of chase episodes: the agents and the chasers, each a Two-Rooms batch with the evaluation dynamics.
class ChaseBatch : public env::EpisodeBatch
{
public:
  ChaseBatch(const env::TwoRoomsGeometry& g, const std::vector<env::Task>& tasks, int first, int n,
             const ChaseConfig& c)
    : agents_(g, n, env::CollisionModel::kSlide, c.seed * 1000003ULL + static_cast<uint64_t>(first)),
      chasers_(g, n, env::CollisionModel::kSlide, c.seed * 1000003ULL + static_cast<uint64_t>(first) + 7919ULL),
      pursuit_(g), speed_(c.chaser_speed), moves_(n, 2)
  {
    env::BatchMatrix a(n, 2), ch(n, 2);
    for (int i = 0; i < n; ++i)
    {
      const auto& t = tasks[static_cast<size_t>(first + i)];
      a.row(i) << t.start[0], t.start[1];
      ch.row(i) << t.goal[0], t.goal[1];
    }
    agents_.reset(a);
    chasers_.reset(ch);
  }
  int size() const override { return agents_.numEnvs(); }
  void goals(env::ObservationBatch& out) override
  {
    prepare(out);
    chasers_.render(out.pixels.data());
  }
  void observe(env::ObservationBatch& out) override
  {
    prepare(out);
    agents_.render(out.pixels.data());
  }
  void step(const env::BatchMatrix& actions) override
  {
    agents_.step(actions);
    // The chaser answers the agent's new position.
    for (int i = 0; i < size(); ++i)
      moves_.row(i) = pursuit_.move(chasers_.states().row(i).transpose(), agents_.states().row(i).transpose(), speed_)
                          .transpose();
    chasers_.step(moves_);
  }
  std::array<double, 2> position(int i) const override { return {agents_.states()(i, 0), agents_.states()(i, 1)}; }
  std::array<double, 2> targetPosition(int i) const override
  {
    return {chasers_.states()(i, 0), chasers_.states()(i, 1)};
  }
  double goalDistance(int i) const override { return (agents_.states().row(i) - chasers_.states().row(i)).norm(); }

private:
  void prepare(env::ObservationBatch& out) const
  {
    out.image = agents_.observationSpec();
    out.proprio_dim = 0;
    out.resize(size());
  }

  env::TwoRoomsEnv agents_, chasers_;
  Pursuit pursuit_;
  double speed_;
  env::BatchMatrix moves_;
};
}  // namespace

ChaseTasks::ChaseTasks(const env::TwoRoomsGeometry& geometry, const ChaseConfig& config)
  : geometry_(geometry), cfg_(config)
{
  Rng rng(cfg_.seed);
  for (int e = 0; e < cfg_.episodes; ++e)
  {
    const bool same_room = cfg_.starts == "same_room" || (cfg_.starts == "mixed" && e % 2 == 0);
    const auto [agent, chaser] = drawStarts(geometry_, cfg_, same_room, rng);
    env::Task t;
    t.start = {agent.x(), agent.y()};
    t.goal = {chaser.x(), chaser.y()};
    t.group = same_room ? "same_room" : "opposite_rooms";
    // target_speed: how fast the target moves, for runners that move it themselves (the ROS chaser node).
    t.info = {{"start_distance", (agent - chaser).norm()}, {"target_speed", cfg_.chaser_speed}};
    tasks_.push_back(t);
  }
}

std::unique_ptr<env::EpisodeBatch> ChaseTasks::start(int first, int n) const
{
  return std::make_unique<ChaseBatch>(geometry_, tasks_, first, n, cfg_);
}

}  // namespace envs
}  // namespace pldm
