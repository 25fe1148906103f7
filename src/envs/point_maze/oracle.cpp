#include "pldm/envs/point_maze/oracle.h"

#include "pldm/envs/point_maze/tasks.h"

#include "pldm/eval/evaluator.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <mutex>
#include <queue>
#include <thread>

namespace pldm
{
namespace eval
{
namespace
{
constexpr double kInf = std::numeric_limits<double>::infinity();
}

GeodesicField::GeodesicField(const env::MazeLayout& layout, const Eigen::Vector2d& goal, double agent_radius,
                             double resolution)
  : res_(resolution)
{
  if (!(resolution > 0.0) || resolution > 0.5)
    throw std::invalid_argument(fmt::format("GeodesicField: resolution {} is outside (0, 0.5]", resolution));
  // Cell (i, j) spans qpos [i - 0.7, i + 0.3] x [j - 0.7, j + 0.3] (layout.h); the grid covers the layout.
  x0_ = -0.7;
  y0_ = -0.7;
  rows_ = static_cast<int>(std::ceil(layout.rows() / res_)) + 1;
  cols_ = static_cast<int>(std::ceil(layout.cols() / res_)) + 1;
  auto free = [&](double qx, double qy) {
    // Free iff the agent's disc of `agent_radius` lies in open cells: test the centre and the 8 disc extremes.
    for (int k = -1; k < 8; ++k)
    {
      double px = qx, py = qy;
      if (k >= 0)
      {
        px += agent_radius * std::cos(k * M_PI / 4.0);
        py += agent_radius * std::sin(k * M_PI / 4.0);
      }
      const env::Cell c = env::cellOf(Eigen::Vector2d(px, py));
      if (!layout.inside(c.i, c.j) || layout.isWall(c.i, c.j))
        return false;
    }
    return true;
  };
  std::vector<char> open(static_cast<size_t>(rows_) * cols_);
  for (int r = 0; r < rows_; ++r)
    for (int c = 0; c < cols_; ++c)
      open[static_cast<size_t>(r) * cols_ + c] = free(x0_ + r * res_, y0_ + c * res_);
  dist_.assign(open.size(), kInf);
  // Seed every free node within one grid step of the goal with its straight-line distance.
  using Item = std::pair<double, int>;
  std::priority_queue<Item, std::vector<Item>, std::greater<Item>> pq;
  const int gr = static_cast<int>(std::lround((goal.x() - x0_) / res_));
  const int gc = static_cast<int>(std::lround((goal.y() - y0_) / res_));
  for (int r = gr - 1; r <= gr + 1; ++r)
    for (int c = gc - 1; c <= gc + 1; ++c)
      if (r >= 0 && c >= 0 && r < rows_ && c < cols_ && open[static_cast<size_t>(r) * cols_ + c])
      {
        const double d = std::hypot(x0_ + r * res_ - goal.x(), y0_ + c * res_ - goal.y());
        dist_[static_cast<size_t>(r) * cols_ + c] = d;
        pq.push({d, r * cols_ + c});
      }
  if (pq.empty())
    throw std::invalid_argument(fmt::format("GeodesicField: the goal ({}, {}) is not in the free space of {}", goal.x(),
                                            goal.y(), layout.compact()));
  while (!pq.empty())
  {
    const auto [d, idx] = pq.top();
    pq.pop();
    if (d > dist_[static_cast<size_t>(idx)])
      continue;
    const int r = idx / cols_, c = idx % cols_;
    for (int dr = -1; dr <= 1; ++dr)
      for (int dc = -1; dc <= 1; ++dc)
      {
        const int nr = r + dr, nc = c + dc;
        if ((dr == 0 && dc == 0) || nr < 0 || nc < 0 || nr >= rows_ || nc >= cols_)
          continue;
        const size_t n = static_cast<size_t>(nr) * cols_ + nc;
        // A diagonal move needs both side nodes free, so that it never cuts a wall corner.
        if (!open[n] || (dr != 0 && dc != 0 && (!open[static_cast<size_t>(r) * cols_ + nc] ||
                                                !open[static_cast<size_t>(nr) * cols_ + c])))
          continue;
        const double nd = d + res_ * std::hypot(dr, dc);
        if (nd < dist_[n])
        {
          dist_[n] = nd;
          pq.push({nd, static_cast<int>(n)});
        }
      }
  }
}

double GeodesicField::operator()(double qx, double qy) const
{
  const double fr = (qx - x0_) / res_, fc = (qy - y0_) / res_;
  const int r0 = static_cast<int>(std::floor(fr)), c0 = static_cast<int>(std::floor(fc));
  // The nearest reachable node among the 4 around the query (plus the way to it); wider rings only when all 4 are
  // blocked (a contact lets the centre sit a hair inside the inflated wall; a query inside a wall searches further).
  double best = kInf;
  const int max_ring = std::max(rows_, cols_);
  for (int ring = 1; ring <= max_ring && best == kInf; ++ring)
    for (int r = r0 - ring + 1; r <= r0 + ring; ++r)
      for (int c = c0 - ring + 1; c <= c0 + ring; ++c)
      {
        if (r < 0 || c < 0 || r >= rows_ || c >= cols_)
          continue;
        const double d = dist_[static_cast<size_t>(r) * cols_ + c];
        if (d < kInf)
          best = std::min(best, d + std::hypot(fr - r, fc - c) * res_);
      }
  return best;
}

MazeOracleConfig MazeOracleConfig::fromConfig(const ConfigNode& node)
{
  MazeOracleConfig c;
  c.cost = node.getEnum("cost", c.cost, {"squared", "geodesic"});
  c.grid_resolution = node.getDouble("grid_resolution", c.grid_resolution, 0.005, 0.5);
  c.batch_envs = static_cast<int>(node.getInt("batch_envs", c.batch_envs, 1, 10000));
  return c;
}

nlohmann::json MazeOracleConfig::toJson() const
{
  return {{"cost", cost}, {"grid_resolution", grid_resolution}, {"batch_envs", batch_envs}};
}

/// One trial's layout, goal and (geodesic cost) distance field.
struct MazeSimulatorDynamics::Trial
{
  env::MazeLayout layout;
  Eigen::Vector2d goal;
  std::unique_ptr<GeodesicField> field;
};

/// A contiguous block of rows stepped by one simulator.
struct MazeSimulatorDynamics::Shard
{
  int64_t first = 0, rows = 0;
  std::unique_ptr<env::PointMazeEnv> sim;
  std::vector<const Trial*> trial;  // per row
  env::BatchMatrix states, actions;
};

MazeSimulatorDynamics::MazeSimulatorDynamics(const env::PointMazePhysics& physics, const MazeOracleConfig& oracle,
                                             int threads)
  : physics_(physics), oracle_(oracle), threads_(threads)
{
  if (threads < 1)
    throw std::invalid_argument(fmt::format("MazeSimulatorDynamics: threads = {} (need >= 1)", threads));
}

MazeSimulatorDynamics::~MazeSimulatorDynamics() = default;

void MazeSimulatorDynamics::setTrials(const std::vector<env::MazeTrial>& trials)
{
  trials_.clear();
  for (const auto& tr : trials)
  {
    auto t = std::make_shared<Trial>();
    t->layout = env::MazeLayout::parse(tr.layout);
    t->goal = tr.goal;
    if (oracle_.cost == "geodesic")
      t->field = std::make_unique<GeodesicField>(t->layout, tr.goal, physics_.agent_radius, oracle_.grid_resolution);
    trials_.push_back(std::move(t));
  }
  shards_.clear();
  last_ = torch::Tensor();
}

void MazeSimulatorDynamics::retain(const std::vector<int64_t>& rows)
{
  std::vector<std::shared_ptr<const Trial>> kept;
  for (auto r : rows)
    kept.push_back(trials_.at(static_cast<size_t>(r)));
  trials_ = std::move(kept);
  shards_.clear();
  last_ = torch::Tensor();
}

double MazeSimulatorDynamics::distance(const Trial& t, double qx, double qy) const
{
  return t.field ? (*t.field)(qx, qy) : std::hypot(qx - t.goal.x(), qy - t.goal.y());
}

torch::Tensor MazeSimulatorDynamics::encode(const double* q, int n) const
{
  if (n != static_cast<int>(trials_.size()))
    throw std::invalid_argument(fmt::format("MazeSimulatorDynamics::encode: {} states for {} trials", n,
                                            trials_.size()));
  auto z = torch::empty({n, 5}, torch::kDouble);
  auto acc = z.accessor<double, 2>();
  for (int i = 0; i < n; ++i)
  {
    const double* qi = q + static_cast<size_t>(i) * 4;
    acc[i][0] = distance(*trials_[static_cast<size_t>(i)], qi[0], qi[1]);
    for (int k = 0; k < 4; ++k)
      acc[i][k + 1] = qi[k];
  }
  return z;
}

std::vector<std::unique_ptr<MazeSimulatorDynamics::Shard>>& MazeSimulatorDynamics::shardsFor(int64_t rows)
{
  auto& shards = shards_[rows];
  if (!shards.empty())
    return shards;
  const int64_t n = static_cast<int64_t>(trials_.size());
  if (n == 0 || rows % n != 0)
    throw std::invalid_argument(fmt::format("MazeSimulatorDynamics: {} rows for {} trials", rows, n));
  const int64_t per = rows / n, count = std::min<int64_t>(threads_, rows);
  for (int64_t j = 0; j < count; ++j)
  {
    auto sh = std::make_unique<Shard>();
    sh->first = rows * j / count;
    sh->rows = rows * (j + 1) / count - sh->first;
    std::vector<env::MazeLayout> layouts;
    for (int64_t r = sh->first; r < sh->first + sh->rows; ++r)
    {
      sh->trial.push_back(trials_[static_cast<size_t>(r / per)].get());
      layouts.push_back(sh->trial.back()->layout);
    }
    sh->sim = std::make_unique<env::PointMazeEnv>(layouts, static_cast<int>(sh->rows), 0, physics_);
    sh->states.resize(sh->rows, 4);
    sh->actions.resize(sh->rows, 2);
    shards.push_back(std::move(sh));
  }
  return shards;
}

torch::Tensor MazeSimulatorDynamics::predict(int, const torch::Tensor& z_in, const torch::Tensor& a_in)
{
  const int64_t rows = z_in.size(0);
  auto& shards = shardsFor(rows);
  // The simulators continue from their own (double, solver warm-started) state when asked for the step after
  // their last prediction; any other input resets them to it.
  const bool continues = last_.defined() && z_in.is_same(last_);
  const auto z = z_in.to(torch::kDouble).contiguous();
  const auto a = a_in.to(torch::kDouble).contiguous();
  auto out = torch::empty({rows, 5}, torch::kDouble);
  const double* zp = z.data_ptr<double>();
  const double* ap = a.data_ptr<double>();
  double* op = out.data_ptr<double>();
  auto run = [&](Shard& sh) {
    if (!continues)
    {
      for (int64_t r = 0; r < sh.rows; ++r)
        for (int k = 0; k < 4; ++k)
          sh.states(r, k) = zp[(sh.first + r) * 5 + k + 1];
      sh.sim->reset(sh.states);
    }
    for (int64_t r = 0; r < sh.rows; ++r)
      for (int c = 0; c < 2; ++c)
        sh.actions(r, c) = std::clamp(ap[(sh.first + r) * 2 + c], -1.0, 1.0);  // d4rl clips each component
    sh.sim->step(sh.actions);
    const auto& st = sh.sim->states();
    for (int64_t r = 0; r < sh.rows; ++r)
    {
      double* o = op + (sh.first + r) * 5;
      o[0] = distance(*sh.trial[static_cast<size_t>(r)], st(r, 0), st(r, 1));
      for (int k = 0; k < 4; ++k)
        o[k + 1] = st(r, k);
    }
  };
  if (shards.size() == 1)
    run(*shards[0]);
  else
  {
    std::vector<std::thread> pool;
    std::exception_ptr error;
    std::mutex mu;
    for (auto& sh : shards)
      pool.emplace_back([&, s = sh.get()] {
        try
        {
          run(*s);
        }
        catch (...)
        {
          std::lock_guard<std::mutex> lock(mu);
          error = std::current_exception();
        }
      });
    for (auto& th : pool)
      th.join();
    if (error)
      std::rethrow_exception(error);
  }
  last_ = out;
  return out;
}

namespace
{
/// The true state as the planner's state, for the oracle agent.
class SimulatorEncoder : public plan::StateEncoder
{
public:
  SimulatorEncoder(std::vector<env::MazeTrial> trials, std::shared_ptr<MazeSimulatorDynamics> dyn)
    : trials_(std::move(trials)), dyn_(std::move(dyn))
  {
  }
  torch::Tensor encode(const env::ObservationBatch& obs) override
  {
    if (obs.state_dim != 4)
      throw std::invalid_argument("simulator_mppi: the observations carry no true (qpos, qvel) state");
    return dyn_->encode(obs.state.data(), obs.n);
  }
  void reset(const std::vector<uint64_t>& ids) override
  {
    std::vector<env::MazeTrial> batch;
    for (auto id : ids)
    {
      if (id >= trials_.size())
        throw std::invalid_argument(fmt::format("simulator_mppi: episode {} of {} trials", id, trials_.size()));
      batch.push_back(trials_[static_cast<size_t>(id)]);
    }
    dyn_->setTrials(batch);
  }
  /// Every goal state is distance 0 (the goal cost then scores c^2 exactly, whatever the field reads at the goal).
  torch::Tensor encodeGoals(const env::ObservationBatch& goals) override
  {
    return torch::zeros({goals.n, 5}, torch::kDouble);
  }
  void retain(const std::vector<int64_t>& rows) override { dyn_->retain(rows); }
  std::vector<std::vector<std::array<float, 2>>> positions(const torch::Tensor& states) const override
  {
    const auto s = states.to(torch::kDouble).contiguous();
    const auto acc = s.accessor<double, 3>();
    std::vector<std::vector<std::array<float, 2>>> out(static_cast<size_t>(s.size(0)));
    for (int64_t i = 0; i < s.size(0); ++i)
      for (int64_t h = 0; h < s.size(1); ++h)
        out[static_cast<size_t>(i)].push_back({static_cast<float>(acc[i][h][1]), static_cast<float>(acc[i][h][2])});
    return out;
  }

private:
  std::vector<env::MazeTrial> trials_;
  std::shared_ptr<MazeSimulatorDynamics> dyn_;
};

}  // namespace

std::unique_ptr<agent::Agent> makeMazeOracleAgent(const std::vector<env::MazeTrial>& trials,
                                                  const plan::MppiConfig& planner, const MazeOracleConfig& oracle,
                                                  const env::PointMazePhysics& physics, int replan_every, int threads)
{
  for (const auto& c : planner.costs)
    if (c.at("type") == "uncertainty" && c.at("weight").get<double>() > 0.0)
      throw std::invalid_argument("simulator_mppi: the uncertainty cost must be off (one exact model, no ensemble)");
  auto dyn = std::make_shared<MazeSimulatorDynamics>(physics, oracle, threads);
  // The simulator takes d4rl's raw actions: the identity normaliser.
  auto mppi = std::make_shared<plan::MppiPlanner>(dyn, data::Normalizer::identity(), planner);
  plan::MpcAgentOptions opts;
  opts.replan_every = replan_every;
  opts.describe = {{"method", "simulator_mppi"}, {"replan_every", replan_every}, {"planner", planner.toJson()},
                   {"oracle", oracle.toJson()}};
  return std::make_unique<plan::MpcAgent>("simulator_mppi", std::make_shared<SimulatorEncoder>(trials, dyn), mppi,
                                          opts);
}

void applyOracleProtocol(const MazeOracleConfig& oracle, env::EvalProtocol& protocol)
{
  protocol.batch_envs = oracle.batch_envs;
  protocol.single_env_timing = 0;
  protocol.stop_on_success = true;  // a decided trial only costs simulator time (success and steps are unchanged)
}

EvalReport evaluateMazeOracle(const std::vector<env::MazeTrial>& trials, const MazeEvalConfig& cfg,
                              const plan::MppiConfig& planner, const MazeOracleConfig& oracle,
                              const env::PointMazePhysics& physics, int threads,
                              const std::function<void(int, int)>& progress)
{
  if (threads < 1)
    throw std::invalid_argument(fmt::format("evaluateMazeOracle: threads = {} (need >= 1)", threads));
  if (trials.empty())
    throw std::invalid_argument("evaluateMazeOracle: no trials");
  auto agent = makeMazeOracleAgent(trials, planner, oracle, physics, cfg.replan_every, threads);
  const envs::PointMazeTasks tasks(trials, physics, env::MazeCameraConfig());
  auto protocol = cfg.protocol();
  applyOracleProtocol(oracle, protocol);
  int64_t last = -1;
  EvalReport report = evaluate(*agent, tasks, protocol, [&](const EvalProgress& p) {
    if (progress && p.steps != last)
      progress(static_cast<int>(p.steps), static_cast<int>(p.total_steps));
    last = p.steps;
  });
  report.method = "simulator_mppi";
  report.threads = threads;
  return report;
}

}  // namespace eval
}  // namespace pldm
