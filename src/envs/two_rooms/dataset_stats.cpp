#include "pldm/envs/two_rooms/dataset_stats.h"

#include "pldm/envs/two_rooms/generator.h"

#include <algorithm>
#include <cmath>

namespace pldm
{
namespace data
{
namespace
{
struct Pt
{
  double x, y;
};
double cross(const Pt& o, const Pt& a, const Pt& b)
{
  return (a.x - o.x) * (b.y - o.y) - (a.y - o.y) * (b.x - o.x);
}
}  // namespace

double maxPairwiseDistance(const float* xy, int64_t n)
{
  if (n < 2)
    return 0.0;
  std::vector<Pt> p(static_cast<size_t>(n));
  for (int64_t i = 0; i < n; ++i)
    p[static_cast<size_t>(i)] = {xy[2 * i], xy[2 * i + 1]};
  std::sort(p.begin(), p.end(), [](const Pt& a, const Pt& b) { return a.x < b.x || (a.x == b.x && a.y < b.y); });
  // Andrew's monotone chain; the diameter is attained between two hull vertices.
  std::vector<Pt> hull(2 * p.size());
  size_t k = 0;
  for (size_t i = 0; i < p.size(); ++i)
  {
    while (k >= 2 && cross(hull[k - 2], hull[k - 1], p[i]) <= 0)
      --k;
    hull[k++] = p[i];
  }
  for (size_t i = p.size() - 1, t = k + 1; i > 0; --i)
  {
    while (k >= t && cross(hull[k - 2], hull[k - 1], p[i - 1]) <= 0)
      --k;
    hull[k++] = p[i - 1];
  }
  hull.resize(std::max<size_t>(k, 1) - (k > 1 ? 1 : 0));
  if (hull.size() < 2)
    hull = {p.front(), p.back()};
  double best = 0.0;
  for (size_t i = 0; i < hull.size(); ++i)
    for (size_t j = i + 1; j < hull.size(); ++j)
      best = std::max(best, std::hypot(hull[i].x - hull[j].x, hull[i].y - hull[j].y));
  return best;
}

DatasetStats computeStats(const TrajectoryDataset& ds, const env::TwoRoomsGeometry& g)
{
  DatasetStats s;
  s.transitions = ds.rows();
  s.trajectories = ds.numTrajectories();
  if (s.trajectories == 0)
    return s;
  s.min_length = s.max_length = ds.length(0);
  int64_t passing = 0, crossing = 0, entering = 0, doorway_states = 0;
  double spread = 0.0;
  for (int64_t t = 0; t < s.trajectories; ++t)
  {
    const int64_t len = ds.length(t);
    const float* loc = ds.locations.data() + 2 * ds.starts[t];
    s.min_length = std::min(s.min_length, len);
    s.max_length = std::max(s.max_length, len);
    passing += passesDoor(g, loc, len);
    int64_t in_doorway = 0;
    for (int64_t i = 0; i < len; ++i)
      in_doorway += loc[2 * i] > g.wallLeft() && loc[2 * i] < g.wallRight();
    entering += in_doorway > 0;
    doorway_states += in_doorway;
    const double x0 = loc[0], x1 = loc[2 * (len - 1)];
    crossing += ((x0 - g.wall_x) > 0) != ((x1 - g.wall_x) > 0);
    spread += maxPairwiseDistance(loc, len);
  }
  s.door_passing_fraction = static_cast<double>(passing) / s.trajectories;
  s.endpoint_crossing_fraction = static_cast<double>(crossing) / s.trajectories;
  s.doorway_entering_fraction = static_cast<double>(entering) / s.trajectories;
  s.doorway_state_fraction = static_cast<double>(doorway_states) / s.transitions;
  s.mean_max_pairwise_distance_px = spread / s.trajectories;
  double sum[4] = {0, 0, 0, 0}, sq[4] = {0, 0, 0, 0}, norm = 0.0;
  const double n = static_cast<double>(s.transitions);
  for (int64_t i = 0; i < s.transitions; ++i)
  {
    const double v[4] = {ds.actions[2 * i], ds.actions[2 * i + 1], ds.locations[2 * i], ds.locations[2 * i + 1]};
    for (int k = 0; k < 4; ++k)
    {
      sum[k] += v[k];
      sq[k] += v[k] * v[k];
    }
    norm += std::hypot(v[0], v[1]);
  }
  auto stdev = [&](int k) { return std::sqrt(std::max(0.0, sq[k] / n - (sum[k] / n) * (sum[k] / n))); };
  s.mean_action_norm = norm / n;
  for (int k = 0; k < 2; ++k)
  {
    s.action_mean[k] = sum[k] / n;
    s.action_std[k] = stdev(k);
    s.location_mean[k] = sum[2 + k] / n;
    s.location_std[k] = stdev(2 + k);
  }
  return s;
}

nlohmann::json DatasetStats::toJson() const
{
  return {{"transitions", transitions},
          {"trajectories", trajectories},
          {"min_length", min_length},
          {"max_length", max_length},
          {"door_passing_fraction", door_passing_fraction},
          {"endpoint_crossing_fraction", endpoint_crossing_fraction},
          {"doorway_entering_fraction", doorway_entering_fraction},
          {"doorway_state_fraction", doorway_state_fraction},
          {"mean_max_pairwise_distance_px", mean_max_pairwise_distance_px},
          {"mean_action_norm", mean_action_norm},
          {"action_mean", {action_mean[0], action_mean[1]}},
          {"action_std", {action_std[0], action_std[1]}},
          {"location_mean", {location_mean[0], location_mean[1]}},
          {"location_std", {location_std[0], location_std[1]}}};
}

}  // namespace data
}  // namespace pldm
