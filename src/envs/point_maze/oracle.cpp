#include "pldm/envs/point_maze/oracle.h"

#include "pldm/envs/point_maze/tasks.h"

#include "pldm/common/rng.h"

#include <fmt/format.h>

#include <algorithm>
#include <atomic>
#include <chrono>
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
  return c;
}

nlohmann::json MazeOracleConfig::toJson() const
{
  return {{"cost", cost}, {"grid_resolution", grid_resolution}};
}

namespace
{
// One trial with oracle MPPI. Mirrors MppiPlanner (reference math, section 4.2): white or AR(1) noise of variance
// noise_sigma, norm bound, eps taken after bounding, S = cost + lambda sum U^T Sigma^-1 eps, softmax weights, one
// update per iteration, the reference / shift / none warm starts.
EpisodeRecord runTrial(const env::MazeTrial& trial, const MazeEvalConfig& cfg, const plan::MppiConfig& pc,
                       const MazeOracleConfig& oc, const env::PointMazePhysics& physics, uint64_t stream)
{
  const auto layout = env::MazeLayout::parse(trial.layout);
  const int S = pc.num_samples;
  env::PointMazeEnv agent({layout}, 1, 0, physics);
  env::PointMazeEnv sims({layout}, S, 0, physics);
  std::unique_ptr<GeodesicField> field;
  if (oc.cost == "geodesic")
    field = std::make_unique<GeodesicField>(layout, trial.goal, physics.agent_radius, oc.grid_resolution);
  auto stepCost = [&](double qx, double qy) {
    const double d = field ? (*field)(qx, qy) : std::hypot(qx - trial.goal.x(), qy - trial.goal.y());
    const double c = pc.goal_l2 ? d : d * d;
    return pc.goal_saturation > 0.0 ? pc.goal_saturation * (1.0 - std::exp(-c / pc.goal_saturation)) : c;
  };
  Rng rng = Rng::derive(pc.seed, stream);
  const double std = std::sqrt(pc.noise_sigma);
  auto bound = [&](double& ax, double& ay) {
    const double n = std::hypot(ax, ay);
    const double s = std::clamp(n, pc.min_step, pc.max_step) / (n + 1e-8);
    ax *= s;
    ay *= s;
  };

  env::BatchMatrix start(1, 4);
  start << trial.start.x(), trial.start.y(), 0.0, 0.0;
  agent.reset(start);
  EpisodeRecord rec = recordOf(envs::mazeTask(trial));
  rec.min_distance = (agent.states().row(0).head<2>().transpose() - trial.goal).norm();
  rec.path.push_back({static_cast<float>(trial.start.x()), static_cast<float>(trial.start.y())});

  Eigen::MatrixXd U;  // nominal [H, 2]
  Eigen::MatrixXd plan_actions;
  bool first = true;
  std::vector<double> eps;
  env::BatchMatrix acts(S, 2), init(S, 4);
  for (int t = 0; t < cfg.max_steps; ++t)
  {
    const int k = t % cfg.replan_every;
    if (k == 0)
    {
      const int H = std::min(cfg.max_steps - t, pc.max_horizon);
      // Warm start (MppiPlanner::resizeNominal).
      if (U.size() == 0 || pc.warm_start == "none")
      {
        U = Eigen::MatrixXd::Zero(H, 2);
        if (first && pc.init_random_rows > 0 && pc.warm_start != "none")
          for (int r = 0; r < std::min(H, pc.init_random_rows); ++r)
            U.row(r) << rng.normal() * std, rng.normal() * std;
      }
      else
      {
        int cur = static_cast<int>(U.rows());
        if (pc.warm_start == "shift")
        {
          const int drop = std::min(cur, cfg.replan_every);
          U = Eigen::MatrixXd(U.bottomRows(cur - drop));
          cur -= drop;
          if (H < cur)
            U = Eigen::MatrixXd(U.topRows(H));
        }
        else if (H < cur)
          U = Eigen::MatrixXd(U.bottomRows(H));
        cur = static_cast<int>(U.rows());
        if (H > cur)
        {
          Eigen::MatrixXd p = Eigen::MatrixXd::Zero(H, 2);
          p.topRows(cur) = U;
          U = p;
        }
      }
      first = false;
      for (int it = 0; it < pc.iterations; ++it)
      {
        // Samples: eps [S, H, 2] (AR(1) over h when noise_correlation > 0), bounded, eps := v - U.
        eps.assign(static_cast<size_t>(S) * H * 2, 0.0);
        const double rho = pc.noise_correlation, inn = std::sqrt(1.0 - rho * rho);
        for (int s = 0; s < S; ++s)
          for (int h = 0; h < H; ++h)
            for (int c = 0; c < 2; ++c)
            {
              const size_t i = (static_cast<size_t>(s) * H + h) * 2 + c;
              const double w = rng.normal() * std;
              eps[i] = h == 0 || rho == 0.0 ? w : rho * eps[i - 2] + inn * w;
            }
        std::vector<double> cost(static_cast<size_t>(S), 0.0), cmin(static_cast<size_t>(S), kInf);
        for (int s = 0; s < S; ++s)
          init.row(s) = agent.states().row(0);
        sims.reset(init);
        for (int h = 0; h < H; ++h)
        {
          for (int s = 0; s < S; ++s)
          {
            const size_t i = (static_cast<size_t>(s) * H + h) * 2;
            double ax = U(h, 0) + eps[i], ay = U(h, 1) + eps[i + 1];
            bound(ax, ay);
            eps[i] = ax - U(h, 0);
            eps[i + 1] = ay - U(h, 1);
            acts(s, 0) = std::clamp(ax, -1.0, 1.0);
            acts(s, 1) = std::clamp(ay, -1.0, 1.0);
          }
          sims.step(acts);
          for (int s = 0; s < S; ++s)
          {
            const double c = stepCost(sims.states()(s, 0), sims.states()(s, 1));
            cost[static_cast<size_t>(s)] += c;
            cmin[static_cast<size_t>(s)] = std::min(cmin[static_cast<size_t>(s)], c);
          }
        }
        double smin = kInf;
        for (int s = 0; s < S; ++s)
        {
          double c = pc.goal_reduction == "min" ? H * cmin[static_cast<size_t>(s)] : cost[static_cast<size_t>(s)];
          c *= pc.goal_weight;
          for (int h = 0; h < H; ++h)
          {
            const size_t i = (static_cast<size_t>(s) * H + h) * 2;
            c += pc.lambda * (U(h, 0) * eps[i] + U(h, 1) * eps[i + 1]) / pc.noise_sigma;
          }
          cost[static_cast<size_t>(s)] = c;
          smin = std::min(smin, c);
        }
        double wsum = 0.0;
        for (int s = 0; s < S; ++s)
        {
          cost[static_cast<size_t>(s)] = std::exp(-(cost[static_cast<size_t>(s)] - smin) / pc.lambda);
          wsum += cost[static_cast<size_t>(s)];
        }
        Eigen::MatrixXd dU = Eigen::MatrixXd::Zero(H, 2);
        for (int s = 0; s < S; ++s)
        {
          const double w = cost[static_cast<size_t>(s)] / wsum;
          if (w < 1e-12)
            continue;
          for (int h = 0; h < H; ++h)
          {
            const size_t i = (static_cast<size_t>(s) * H + h) * 2;
            dU(h, 0) += w * eps[i];
            dU(h, 1) += w * eps[i + 1];
          }
        }
        U += dU;
      }
      plan_actions = U;
      for (int h = 0; h < plan_actions.rows(); ++h)
        bound(plan_actions(h, 0), plan_actions(h, 1));
    }
    env::BatchMatrix a(1, 2);
    const int row = std::min<int>(k, static_cast<int>(plan_actions.rows()) - 1);
    a << std::clamp(plan_actions(row, 0), -1.0, 1.0), std::clamp(plan_actions(row, 1), -1.0, 1.0);
    agent.step(a);
    const double d = (agent.states().row(0).head<2>().transpose() - trial.goal).norm();
    rec.min_distance = std::min(rec.min_distance, d);
    if (d < physics.success_distance && rec.steps_to_success < 0)
      rec.steps_to_success = t + 1;
    rec.path.push_back({static_cast<float>(agent.states()(0, 0)), static_cast<float>(agent.states()(0, 1))});
    if (rec.steps_to_success >= 0)
      break;  // decided; the rest would only cost (the path and final distance end here)
  }
  rec.success = rec.steps_to_success >= 0;
  rec.final_distance = (agent.states().row(0).head<2>().transpose() - trial.goal).norm();
  return rec;
}
}  // namespace

EvalReport evaluateMazeOracle(const std::vector<env::MazeTrial>& trials, const MazeEvalConfig& cfg,
                              const plan::MppiConfig& planner, const MazeOracleConfig& oracle,
                              const env::PointMazePhysics& physics, int threads,
                              const std::function<void(int, int)>& progress)
{
  if (threads < 1)
    throw std::invalid_argument(fmt::format("evaluateMazeOracle: threads = {} (need >= 1)", threads));
  const auto t0 = std::chrono::steady_clock::now();
  const int total = cfg.max_trials > 0 ? std::min<int>(cfg.max_trials, static_cast<int>(trials.size()))
                                       : static_cast<int>(trials.size());
  EvalReport report;
  report.env = "point_maze";
  report.method = "simulator_mppi";
  report.threads = threads;
  report.records.resize(static_cast<size_t>(total));
  std::atomic<int> next{0}, done{0};
  std::mutex mu;
  std::exception_ptr error;
  auto worker = [&]() {
    for (int i = next++; i < total; i = next++)
    {
      try
      {
        // Stream = trial index, so a trial's samples do not depend on the thread count.
        report.records[static_cast<size_t>(i)] =
            runTrial(trials[static_cast<size_t>(i)], cfg, planner, oracle, physics, static_cast<uint64_t>(i));
      }
      catch (...)
      {
        std::lock_guard<std::mutex> lock(mu);
        if (!error)
          error = std::current_exception();
        next = total;
      }
      const int d = ++done;
      if (progress)
      {
        std::lock_guard<std::mutex> lock(mu);
        progress(d, total);
      }
    }
  };
  std::vector<std::thread> pool;
  for (int k = 0; k < std::min(threads, std::max(total, 1)); ++k)
    pool.emplace_back(worker);
  for (auto& th : pool)
    th.join();
  if (error)
    std::rethrow_exception(error);
  for (int i = cfg.record_paths; i < total; ++i)
    report.records[static_cast<size_t>(i)].path.clear();
  report.tally();
  report.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return report;
}

}  // namespace eval
}  // namespace pldm
