#include "pldm/envs/two_rooms/stream_dataset.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <unordered_map>

namespace pldm
{
namespace data
{
TrajectoryDataset datasetFromStream(std::vector<StampedPoint> states, const std::vector<StampedPoint>& actions,
                                    const env::TwoRoomsGeometry& geometry, const StreamDatasetOptions& opt,
                                    StreamDatasetStats* stats_out)
{
  StreamDatasetStats st;
  st.states = static_cast<int64_t>(states.size());
  st.actions = static_cast<int64_t>(actions.size());
  auto finite = [](const StampedPoint& p) { return std::isfinite(p.x) && std::isfinite(p.y); };
  for (const auto& p : states)
    if (!finite(p))
      throw DataError(fmt::format("stream: state at stamp {} ns is not finite ({}, {})", p.stamp_ns, p.x, p.y));
  std::unordered_map<int64_t, StampedPoint> by_stamp;
  for (const auto& a : actions)
  {
    if (!finite(a))
      throw DataError(fmt::format("stream: action at stamp {} ns is not finite ({}, {})", a.stamp_ns, a.x, a.y));
    by_stamp[a.stamp_ns] = a;
  }
  std::stable_sort(states.begin(), states.end(),
                   [](const StampedPoint& a, const StampedPoint& b) { return a.stamp_ns < b.stamp_ns; });
  // Stamps of actions whose state is missing: each marks a lost state message.
  std::vector<int64_t> orphans;
  {
    std::unordered_map<int64_t, bool> state_stamps;
    for (const auto& s : states)
      state_stamps[s.stamp_ns] = true;
    for (const auto& kv : by_stamp)
      if (!state_stamps.count(kv.first))
        orphans.push_back(kv.first);
    std::sort(orphans.begin(), orphans.end());
  }
  auto orphanBetween = [&](int64_t a, int64_t b) {
    const auto it = std::upper_bound(orphans.begin(), orphans.end(), a);
    return it != orphans.end() && *it < b;
  };

  TrajectoryDataset ds;
  std::vector<float> loc, act;
  int64_t matched = 0;
  auto flush = [&]() {
    const int64_t len = static_cast<int64_t>(loc.size() / 2);
    if (len > 0 && len < opt.min_length)
      ++st.dropped_short;
    else if (len > 0)
    {
      const int64_t piece = opt.split_length > 0 ? opt.split_length : len;
      for (int64_t first = 0; first < len; first += piece)
      {
        const int64_t n = std::min(piece, len - first);
        if (n < opt.min_length)
        {
          ++st.dropped_short;
          continue;
        }
        ds.append(loc.data() + 2 * first, act.data() + 2 * first, n);
      }
    }
    loc.clear();
    act.clear();
  };
  for (size_t i = 0; i < states.size(); ++i)
  {
    const StampedPoint& s = states[i];
    if (!loc.empty())
    {
      const bool lost = orphanBetween(states[i - 1].stamp_ns, s.stamp_ns);
      const bool gap = opt.max_gap_s > 0.0 &&
                       static_cast<double>(s.stamp_ns - states[i - 1].stamp_ns) * 1e-9 > opt.max_gap_s;
      if (lost || gap)
      {
        // The previous action's result is not this state, so end the trajectory there.
        st.lost_states += lost ? 1 : 0;
        st.gaps += gap ? 1 : 0;
        act[act.size() - 2] = act[act.size() - 1] = 0.f;
        flush();
      }
    }
    loc.push_back(s.x);
    loc.push_back(s.y);
    const auto it = by_stamp.find(s.stamp_ns);
    if (it == by_stamp.end())
    {
      act.push_back(0.f);
      act.push_back(0.f);
      flush();
      continue;
    }
    ++matched;
    act.push_back(it->second.x);
    act.push_back(it->second.y);
  }
  if (!act.empty())
    act[act.size() - 2] = act[act.size() - 1] = 0.f;  // the recording ended before this action's result
  flush();
  st.unmatched_actions = st.actions - matched;
  st.trajectories = ds.numTrajectories();
  st.rows = ds.rows();
  if (stats_out)
    *stats_out = st;
  if (ds.numTrajectories() == 0)
    throw DataError(fmt::format("stream: no trajectory of at least {} rows ({} states, {} actions, {} matched)",
                                opt.min_length, st.states, st.actions, matched));
  ds.metadata = {{"format_version", kDatasetFormatVersion},
                 {"source", "stream"},
                 // where datasetGeometry() looks for the layout
                 {"generator", {{"name", "stream"}, {"geometry", geometry.toJson()}}},
                 {"stream",
                  {{"states", st.states}, {"actions", st.actions}, {"matched", matched}, {"gaps", st.gaps},
                   {"lost_states", st.lost_states}}}};
  ds.validate("stream dataset");
  return ds;
}

}  // namespace data
}  // namespace pldm
