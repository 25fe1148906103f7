#include "pldm/envs/two_rooms/generator.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <numeric>

namespace pldm
{
namespace data
{
namespace
{
using Vec2 = Eigen::Vector2d;

/// Reference `DotDataset.generate_actions`: a persistent heading theta_t = theta_{t-1} + VonMises(0, kappa), wrapped
/// by fmod(., 2 pi), with i.i.d. truncated-normal step sizes. Writes n_actions rows to `out` (x, y pairs).
void headingWalk(const TwoRoomsDatasetConfig& c, double kappa, double theta0, int n_actions, Rng& rng,
                 std::vector<double>& out)
{
  out.resize(2 * static_cast<size_t>(n_actions));
  double theta = theta0;
  std::vector<double> angles(static_cast<size_t>(n_actions));
  for (int i = 0; i < n_actions; ++i)
  {
    if (i > 0)
      theta = std::fmod(theta + rng.vonMises(0.0, kappa), 2.0 * M_PI);
    angles[static_cast<size_t>(i)] = theta;
  }
  for (int i = 0; i < n_actions; ++i)
  {
    const double step = rng.truncatedNormal(c.step_mean, c.step_std, c.step_min, c.step_max);
    out[2 * i] = step * std::cos(angles[static_cast<size_t>(i)]);
    out[2 * i + 1] = step * std::sin(angles[static_cast<size_t>(i)]);
  }
}

/// Reference `DotDataset.generate_state`: uniform in the border box, moved out of the wall slab if it lands there.
Vec2 randomStart(const env::TwoRoomsGeometry& g, Rng& rng)
{
  const double lo = g.borderLow(), hi = g.borderHigh();
  // y is drawn before x: the order GCC has always used for these two arguments, sequenced
  // so that every compiler draws alike (C++ leaves the order of arguments unspecified).
  const double y = lo + rng.uniform() * (hi - lo);
  Vec2 p(lo + rng.uniform() * (hi - lo), y);
  const bool in_slab = p.x() >= g.wallLeft() && p.x() <= g.wallRight();
  const bool off_door = p.y() < g.doorBottom() || p.y() > g.doorTop();
  if (in_slab && off_door)
    p.x() = rng.uniform() < 0.5 ? rng.uniform(lo, g.wallLeft()) : rng.uniform(g.wallRight(), hi);
  return p;
}

/// Reference `WallDataset.generate_cross_wall_state_and_actions` for one trajectory.
void doorTrajectory(const TwoRoomsDatasetConfig& c, double kappa, Rng& rng, Vec2& start, std::vector<double>& acts)
{
  const env::TwoRoomsGeometry& g = c.geometry;
  const int n = c.episode_length;
  const int n_act = n - 1;
  const double door_y = rng.truncatedNormal(g.door_y, 1.4, g.doorBottom(), g.doorTop());  // y before x, as above
  const Vec2 door(rng.uniform(g.wallLeft(), g.wallRight()), door_y);
  const int step = static_cast<int>(rng.uniformInt(1, n - 1));
  const double theta = M_PI + (rng.uniform() - 0.5) * M_PI / 2.0;  // pointing left
  std::vector<double> left, right;
  headingWalk(c, kappa, theta, n_act, rng, left);
  headingWalk(c, kappa, std::atan2(-std::sin(theta), -std::cos(theta)), n_act, rng, right);

  // Left walk reversed in time and negated (arriving at the door), then the right walk after the door.
  acts.assign(2 * static_cast<size_t>(n_act), 0.0);
  int k = 0;
  for (int i = step - 1; i >= 0; --i, ++k)
  {
    acts[2 * k] = -left[2 * i];
    acts[2 * k + 1] = -left[2 * i + 1];
  }
  for (int i = 1; i < n - step; ++i, ++k)
  {
    acts[2 * k] = right[2 * i];
    acts[2 * k + 1] = right[2 * i + 1];
  }
  int before = step;
  if (rng.uniform() < 0.5)
  {
    // Right-to-left: the whole sequence reversed and negated. The reference then sums n - step actions.
    std::vector<double> rev(acts.size());
    for (int i = 0; i < n_act; ++i)
    {
      rev[2 * i] = -acts[2 * (n_act - 1 - i)];
      rev[2 * i + 1] = -acts[2 * (n_act - 1 - i) + 1];
    }
    acts.swap(rev);
    before = n - step;
  }
  Vec2 sum(0.0, 0.0);
  for (int i = 0; i < before && i < n_act; ++i)
    sum += Vec2(acts[2 * i], acts[2 * i + 1]);
  start = door - sum;
  start.x() = std::clamp(start.x(), g.borderLow() + 0.01, g.borderHigh() - 0.01);
  start.y() = std::clamp(start.y(), g.borderLow() + 0.01, g.borderHigh() - 0.01);
}
}  // namespace

int64_t TwoRoomsDatasetConfig::numTrajectories() const
{
  return std::max<int64_t>(1, std::llround(static_cast<double>(transitions) / rowsPerTrajectory()));
}

const Params<TwoRoomsDatasetConfig>& TwoRoomsDatasetConfig::params()
{
  using C = TwoRoomsDatasetConfig;
  static const auto table =
      Params<C>()
          .add("name", &C::name, "two_rooms", {}, "the dataset's name")
          .add("transitions", &C::transitions, 3000000, 1, 2000000000,
               "target row count: the set holds round(transitions / (episode_length - 1)) trajectories")
          .add("seed", &C::seed, 0, 0, std::numeric_limits<int64_t>::max(), "the generator's random stream")
          .add("episode_length", &C::episode_length, 91, 2, 100000,
               "states generated per trajectory (the reference's n_steps); episode_length - 1 rows are stored")
          .add("batch_size", &C::batch_size, 1024, 1, 1000000,
               "the door-crossing quota applies per batch of this many trajectories")
          .add("door_crossing_rate", &C::door_crossing_rate, 0.6, 0.0, 1.0,
               "share of each batch constructed to pass the door (the reference's cross_wall_rate)")
          .add("non_random_fraction", &C::non_random_fraction, 1.0, 0.0, 1.0,
               "share of trajectories from the good generator; the rest are uniformly random");
  return table;
}

const Params<TwoRoomsDatasetConfig>& TwoRoomsDatasetConfig::actionParams()
{
  using C = TwoRoomsDatasetConfig;
  static const auto table =
      Params<C>()
          .add("good_kappa", &C::good_kappa, 5.0, 1e-9, 1e9,
               "Von Mises concentration of the heading increments (good quality)")
          .add("random_kappa", &C::random_kappa, 1e-6, 1e-9, 1e9,
               "the same for the uniformly random generator (i.i.d. uniform headings)")
          .add("step_mean", &C::step_mean, 1.0, 0.0, 20.0, "mean of the truncated-normal step size, px")
          .add("step_std", &C::step_std, 0.4, 1e-6, 20.0, "its standard deviation, px")
          .add("step_min", &C::step_min, 0.2, 0.0, 20.0, "its lower bound, px")
          .add("step_max", &C::step_max, 1.8, 0.0, 20.0, "its upper bound, px");
  return table;
}

TwoRoomsDatasetConfig TwoRoomsDatasetConfig::fromConfig(const ConfigNode& root)
{
  TwoRoomsDatasetConfig c;
  root.getEnum("env", "two_rooms", {"two_rooms"});  // pldm_generate's choice of environment; a maze config fails here
  params().read(root, c);
  c.geometry = env::TwoRoomsGeometry::fromConfig(root.child("geometry"));
  const ConfigNode a = root.child("actions");
  actionParams().read(a, c);
  if (!(c.step_min < c.step_max))
    a.fail("step_min", fmt::format("= {} must be below step_max = {}", c.step_min, c.step_max));
  // Rejection sampling needs a reasonable mass inside [min, max].
  const double mass = 0.5 * (std::erf((c.step_max - c.step_mean) / (c.step_std * M_SQRT2)) -
                             std::erf((c.step_min - c.step_mean) / (c.step_std * M_SQRT2)));
  if (mass < 1e-3)
    a.fail("step_mean", fmt::format("/ step_std leave only {:.2g} of the mass in [step_min, step_max]", mass));
  c.wall_crossing_rate = root.getOptionalDouble("wall_crossing_rate", 0.0, 1.0);
  c.collision = env::collisionModelFromString(root.getEnum("collision", "reject", {"reject", "slide"}));
  return c;
}

nlohmann::json TwoRoomsDatasetConfig::toJson() const
{
  nlohmann::json j = params().toJson(*this);
  j["env"] = "two_rooms";
  j["geometry"] = geometry.toJson();
  j["actions"] = actionParams().toJson(*this);
  j["wall_crossing_rate"] = wall_crossing_rate ? nlohmann::json(*wall_crossing_rate) : nlohmann::json(nullptr);
  j["collision"] = env::toString(collision);
  return j;
}

env::TwoRoomsGeometry datasetGeometry(const TrajectoryDataset& ds)
{
  if (ds.metadata.contains("generator") && ds.metadata["generator"].contains("geometry"))
    return env::TwoRoomsGeometry::fromJson(ds.metadata["generator"]["geometry"]);
  return env::TwoRoomsGeometry();
}

bool passesDoor(const env::TwoRoomsGeometry& g, const float* locations, int64_t len)
{
  float mn = locations[0], mx = locations[0];
  for (int64_t i = 1; i < len; ++i)
  {
    mn = std::min(mn, locations[2 * i]);
    mx = std::max(mx, locations[2 * i]);
  }
  return mn < g.wallLeft() && mx > g.wallRight();
}

void generateTwoRoomsBatch(const TwoRoomsDatasetConfig& c, double kappa, int64_t count, Rng& rng, TrajectoryDataset& out)
{
  const int n = c.episode_length;
  const int rows = n - 1;
  const int64_t door_count = static_cast<int64_t>(std::ceil(static_cast<double>(count) * c.door_crossing_rate - 1e-9));
  std::vector<double> acts;
  std::vector<float> loc(2 * static_cast<size_t>(rows)), act(2 * static_cast<size_t>(rows));
  for (int64_t b = 0; b < count; ++b)
  {
    Vec2 p;
    if (b < door_count)
    {
      doorTrajectory(c, kappa, rng, p, acts);
    }
    else
    {
      p = randomStart(c.geometry, rng);
      headingWalk(c, kappa, rng.uniform() * 2.0 * M_PI, rows, rng, acts);
    }
    for (int t = 0; t < rows; ++t)
    {
      loc[2 * t] = static_cast<float>(p.x());
      loc[2 * t + 1] = static_cast<float>(p.y());
      act[2 * t] = static_cast<float>(acts[2 * t]);
      act[2 * t + 1] = static_cast<float>(acts[2 * t + 1]);
      // Simulate with the float32 action that is stored, so that replaying the file reproduces the locations.
      const Vec2 a(act[2 * t], act[2 * t + 1]);
      p = c.collision == env::CollisionModel::kReject ? env::stepReject(c.geometry, p, a)
                                                      : env::stepSlide(c.geometry, p, a, rng);
    }
    out.append(loc.data(), act.data(), rows);
  }
}

namespace
{
/// `count` trajectories of one generator, in reference batches of cfg.batch_size.
void generateSet(const TwoRoomsDatasetConfig& c, double kappa, int64_t count, Rng& rng, TrajectoryDataset& out,
                 int64_t& done, int64_t total, const ProgressFn& progress)
{
  for (int64_t first = 0; first < count; first += c.batch_size)
  {
    const int64_t m = std::min<int64_t>(c.batch_size, count - first);
    generateTwoRoomsBatch(c, kappa, m, rng, out);
    done += m;
    if (progress)
      progress(done, total);
  }
}

/// The good/random mix of `count` trajectories (reference combine_two_datasets.py: int(N f) good, rest random, shuffled).
TrajectoryDataset generateMix(const TwoRoomsDatasetConfig& c, int64_t count, uint64_t stream, int64_t& done,
                              int64_t total, const ProgressFn& progress)
{
  const int64_t n_good = static_cast<int64_t>(std::floor(static_cast<double>(count) * c.non_random_fraction + 1e-9));
  Rng good_rng = Rng::derive(c.seed, 2 * stream + 1);
  Rng random_rng = Rng::derive(c.seed, 2 * stream + 2);
  TrajectoryDataset set;
  generateSet(c, c.good_kappa, n_good, good_rng, set, done, total, progress);
  generateSet(c, c.random_kappa, count - n_good, random_rng, set, done, total, progress);
  if (n_good > 0 && n_good < count)
  {
    std::vector<int64_t> order(static_cast<size_t>(count));
    std::iota(order.begin(), order.end(), 0);
    Rng shuffle_rng = Rng::derive(c.seed, 1000 + stream);
    shuffle_rng.shuffle(order.begin(), order.end());
    set = set.select(order);
  }
  return set;
}
}  // namespace

TrajectoryDataset generateTwoRoomsDataset(const TwoRoomsDatasetConfig& c, const ProgressFn& progress)
{
  c.geometry.validate(c.name);
  const int64_t n = c.numTrajectories();
  int64_t done = 0;
  TrajectoryDataset ds;
  if (!c.wall_crossing_rate)
  {
    ds = generateMix(c, n, 0, done, n, progress);
  }
  else
  {
    // Reference select_wc.py: pool generated trajectories, then sample round(N r) door-passing and the rest
    // non-passing, uniformly within each class. The pool grows until both classes have enough members.
    const int64_t want_pass = std::llround(static_cast<double>(n) * *c.wall_crossing_rate);
    const int64_t want_other = n - want_pass;
    TrajectoryDataset pool;
    std::vector<int64_t> pass, other;
    for (uint64_t stream = 0; static_cast<int64_t>(pass.size()) < want_pass || static_cast<int64_t>(other.size()) < want_other;
         ++stream)
    {
      if (stream >= 64)
        throw std::runtime_error(fmt::format(
            "{}: cannot reach wall_crossing_rate {} from this generator (after {} trajectories: {} passing, {} not)",
            c.name, *c.wall_crossing_rate, pool.numTrajectories(), pass.size(), other.size()));
      const int64_t before = pool.numTrajectories();
      const TrajectoryDataset part = generateMix(c, n, stream, done, 2 * n, progress);
      pool.appendAll(part);
      for (int64_t t = before; t < pool.numTrajectories(); ++t)
        (passesDoor(c.geometry, pool.locations.data() + 2 * pool.starts[t], pool.length(t)) ? pass : other).push_back(t);
    }
    Rng sel = Rng::derive(c.seed, 999);
    sel.shuffle(pass.begin(), pass.end());
    sel.shuffle(other.begin(), other.end());
    std::vector<int64_t> chosen(pass.begin(), pass.begin() + want_pass);
    chosen.insert(chosen.end(), other.begin(), other.begin() + want_other);
    sel.shuffle(chosen.begin(), chosen.end());
    ds = pool.select(chosen);
  }
  ds.metadata = nlohmann::json::object();
  ds.metadata["generator"] = c.toJson();
  return ds;
}

}  // namespace data
}  // namespace pldm
