#include "pldm/methods/gcrl/goal_sampler.h"

#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <stdexcept>
#include <string>
#include <vector>

namespace pldm
{
namespace methods
{
namespace
{
// Three trajectories: rows 0-4, 5-11 and 12-19.
GoalSampler smallSampler()
{
  return GoalSampler({0, 5, 12, 20});
}

// `n` trajectories of `len` rows each.
std::vector<int64_t> equalStarts(int64_t n, int64_t len)
{
  std::vector<int64_t> starts;
  for (int64_t i = 0; i <= n; ++i)
    starts.push_back(i * len);
  return starts;
}

std::string invalidArgumentOf(const std::vector<int64_t>& starts)
{
  try
  {
    GoalSampler s(starts);
  }
  catch (const std::invalid_argument& e)
  {
    return e.what();
  }
  return "";
}
}  // namespace

TEST(GoalSampler, RejectsMalformedStarts)
{
  for (const auto& starts : std::vector<std::vector<int64_t>>{
           {}, {0}, {1, 5}, {0, 5, 5, 10}, {0, 6, 4}, {0, 1, 2, 3}})
  {
    const std::string msg = invalidArgumentOf(starts);
    EXPECT_EQ(msg.rfind("GoalSampler: ", 0), 0u) << "starts of size " << starts.size() << ": '" << msg << "'";
  }
  // One two-row trajectory among single rows is enough.
  EXPECT_NO_THROW(GoalSampler({0, 1, 3, 4}));
}

TEST(GoalSampler, FinalRowAndAhead)
{
  const auto s = smallSampler();
  EXPECT_EQ(s.rows(), 20);
  EXPECT_EQ(s.finalRow(0), 4);
  EXPECT_EQ(s.finalRow(4), 4);
  EXPECT_EQ(s.finalRow(5), 11);
  EXPECT_EQ(s.finalRow(11), 11);
  EXPECT_EQ(s.finalRow(12), 19);
  EXPECT_EQ(s.finalRow(19), 19);
  EXPECT_EQ(s.ahead(3, 10), 4);
  EXPECT_EQ(s.ahead(5, 2), 7);
  EXPECT_EQ(s.ahead(5, 0), 5);
  EXPECT_EQ(s.ahead(11, 1), 11);
  EXPECT_EQ(s.ahead(12, INT64_MAX), 19);
  EXPECT_THROW(s.finalRow(-1), std::out_of_range);
  EXPECT_THROW(s.finalRow(20), std::out_of_range);
  EXPECT_THROW(s.ahead(20, 1), std::out_of_range);
  EXPECT_THROW(s.ahead(3, -1), std::invalid_argument);
}

TEST(GoalSampler, SampleStateSkipsLastRowsAndIsUniform)
{
  const auto s = smallSampler();
  Rng rng(11);
  const int n = 51000;
  std::map<int64_t, int> counts;
  for (int i = 0; i < n; ++i)
    ++counts[s.sampleState(rng)];
  // Rows with a successor: 0-3, 5-10, 12-18.
  std::vector<int64_t> expected_rows;
  for (int64_t r = 0; r < 20; ++r)
  {
    if (r != 4 && r != 11 && r != 19)
      expected_rows.push_back(r);
  }
  ASSERT_EQ(counts.size(), expected_rows.size());
  const double expected = static_cast<double>(n) / expected_rows.size();  // 3000, sd ~53
  for (int64_t r : expected_rows)
  {
    ASSERT_EQ(counts.count(r), 1u) << "row " << r << " never drawn";
    EXPECT_NEAR(counts[r], expected, 0.1 * expected) << "row " << r;
  }
}

TEST(GoalSampler, GeometricOffsetsFollowTheDiscount)
{
  const GoalSampler s({0, 100000});
  const double discount = 0.99;
  Rng rng(3);
  const int n = 50000;
  double sum = 0.0;
  int ones = 0;
  for (int i = 0; i < n; ++i)
  {
    const int64_t g = s.sampleFuture(0, true, discount, rng);
    ASSERT_GE(g, 1);
    sum += static_cast<double>(g);
    ones += g == 1;
  }
  // Mean 1 / (1 - discount) = 100 (sd of the mean ~0.45); P(k = 1) = 0.01 (sd ~4.5e-4).
  EXPECT_NEAR(sum / n, 100.0, 3.0);
  EXPECT_NEAR(static_cast<double>(ones) / n, 0.01, 0.0025);

  // Five rows before the end, every k >= 5 lands on the final row: mass P(k >= 5) = discount^4 (sd ~8.8e-4).
  const int64_t f = 99999;
  const int64_t r = f - 5;
  int at_final = 0;
  std::map<int64_t, int> counts;
  for (int i = 0; i < n; ++i)
  {
    const int64_t g = s.sampleFuture(r, true, discount, rng);
    ASSERT_GT(g, r);
    ASSERT_LE(g, f);
    ++counts[g];
    at_final += g == f;
  }
  EXPECT_NEAR(static_cast<double>(at_final) / n, std::pow(discount, 4), 0.005);
  // The rows before the end keep their geometric masses (1 - discount) discount^(k-1).
  for (int64_t k = 1; k <= 4; ++k)
    EXPECT_NEAR(static_cast<double>(counts[r + k]) / n, (1 - discount) * std::pow(discount, k - 1), 0.0025) << k;
}

TEST(GoalSampler, GeometricEdgeCases)
{
  const auto s = smallSampler();
  Rng rng(5);
  for (int i = 0; i < 100; ++i)
  {
    EXPECT_EQ(s.sampleFuture(5, true, 0.0, rng), 6);   // discount 0: always the successor
    EXPECT_EQ(s.sampleFuture(5, true, 1.0, rng), 11);  // discount 1: no finite offset, the trajectory's end
    EXPECT_EQ(s.sampleFuture(11, true, 0.9, rng), 11);  // already last: itself
  }
}

TEST(GoalSampler, UniformFutureUsesOgbenchRounding)
{
  const auto s = smallSampler();
  Rng rng(7);
  const int n = 50000;
  // r = 5, f = 11: a continuous uniform on [6, 11] rounded; the interior rows 7-10 get 1 / (11 - 6) = 0.2 each,
  // the end rows 6 and 11 half of that (sd of a 0.2 frequency ~0.0018).
  std::map<int64_t, int> counts;
  for (int i = 0; i < n; ++i)
  {
    const int64_t g = s.sampleFuture(5, false, 0.99, rng);
    ASSERT_GE(g, 6);
    ASSERT_LE(g, 11);
    ++counts[g];
  }
  for (int64_t g = 6; g <= 11; ++g)
  {
    const double expected = (g == 6 || g == 11) ? 0.1 : 0.2;
    EXPECT_NEAR(static_cast<double>(counts[g]) / n, expected, 0.01) << "row " << g;
  }
  for (int i = 0; i < 100; ++i)
  {
    EXPECT_EQ(s.sampleFuture(10, false, 0.99, rng), 11);  // one row ahead: only the final row
    EXPECT_EQ(s.sampleFuture(11, false, 0.99, rng), 11);  // the final row: itself
    EXPECT_EQ(s.sampleFuture(19, false, 0.99, rng), 19);
  }
}

TEST(GoalSampler, GoalMixtureMatchesItsProbabilities)
{
  // 1000 trajectories of 50 rows: a random goal lands on r or in r's future with probability < 50 / 50000, so the
  // exact expectations below differ from (p_cur, p_traj, p_rand) by at most 0.3 * 1e-3.
  const int64_t len = 50;
  const GoalSampler s(equalStarts(1000, len));
  const double nrows = static_cast<double>(s.rows());
  GoalMix mix;
  mix.p_curgoal = 0.2;
  mix.p_trajgoal = 0.5;
  mix.p_randomgoal = 0.3;
  mix.geom_sample = true;
  ASSERT_EQ(mix.check("mix"), "");
  Rng rng(13);
  const int n = 100000;
  int same = 0, future = 0, other = 0;
  double e_same = 0.0, e_future = 0.0;
  for (int i = 0; i < n; ++i)
  {
    const int64_t r = s.sampleState(rng);
    const int64_t f = s.finalRow(r);
    const int64_t g = s.sampleGoal(r, mix, 0.99, rng);
    ASSERT_GE(g, 0);
    ASSERT_LT(g, s.rows());
    if (g == r)
      ++same;
    else if (g > r && g <= f)
      ++future;
    else
      ++other;
    // Exact per-draw expectations: a trajectory goal is never r here (r has a successor).
    e_same += mix.p_curgoal + mix.p_randomgoal / nrows;
    e_future += mix.p_trajgoal + mix.p_randomgoal * static_cast<double>(f - r) / nrows;
  }
  e_same /= n;
  e_future /= n;
  // sd of a frequency near 0.5 over 1e5 draws is ~0.0016: 0.01 is about six of them.
  EXPECT_NEAR(static_cast<double>(same) / n, e_same, 0.01);
  EXPECT_NEAR(static_cast<double>(future) / n, e_future, 0.01);
  EXPECT_NEAR(static_cast<double>(other) / n, 1.0 - e_same - e_future, 0.01);
  // And the nominal mixture, to the same tolerance.
  EXPECT_NEAR(static_cast<double>(same) / n, 0.2, 0.01);
  EXPECT_NEAR(static_cast<double>(future) / n, 0.5, 0.01);
  EXPECT_NEAR(static_cast<double>(other) / n, 0.3, 0.01);
}

TEST(GoalSampler, UniformFutureMixtureStaysInTheTrajectory)
{
  const GoalSampler s(equalStarts(20, 30));
  GoalMix mix;  // the default: always a future state of the trajectory
  Rng rng(17);
  for (int i = 0; i < 5000; ++i)
  {
    const int64_t r = s.sampleState(rng);
    const int64_t g = s.sampleGoal(r, mix, 0.99, rng);
    ASSERT_GT(g, r);
    ASSERT_LE(g, s.finalRow(r));
  }
}

TEST(GoalSampler, CurrentGoalOnlyReturnsTheState)
{
  const auto s = smallSampler();
  GoalMix mix;
  mix.p_curgoal = 1.0;
  mix.p_trajgoal = 0.0;
  Rng rng(19);
  for (int64_t r = 0; r < s.rows(); ++r)
    EXPECT_EQ(s.sampleGoal(r, mix, 0.99, rng), r);
}

TEST(GoalSampler, SameSeedSameGoals)
{
  const GoalSampler s(equalStarts(100, 40));
  GoalMix mix;
  mix.p_curgoal = 0.2;
  mix.p_trajgoal = 0.5;
  mix.p_randomgoal = 0.3;
  mix.geom_sample = true;
  auto draw = [&](uint64_t seed)
  {
    Rng rng(seed);
    std::vector<int64_t> out;
    for (int i = 0; i < 1000; ++i)
    {
      const int64_t r = s.sampleState(rng);
      out.push_back(r);
      out.push_back(s.sampleGoal(r, mix, 0.99, rng));
    }
    return out;
  };
  EXPECT_EQ(draw(23), draw(23));
  EXPECT_NE(draw(23), draw(24));
}

TEST(GoalMix, CheckNamesWhatIsWrong)
{
  GoalMix ok;
  ok.p_curgoal = 0.2;
  ok.p_trajgoal = 0.5;
  ok.p_randomgoal = 0.3;
  EXPECT_EQ(ok.check("value_goals"), "");
  EXPECT_EQ(GoalMix().check("value_goals"), "");

  GoalMix short_sum = ok;
  short_sum.p_randomgoal = 0.2;
  std::string msg = short_sum.check("value_goals");
  EXPECT_EQ(msg.rfind("value_goals: ", 0), 0u) << msg;
  EXPECT_NE(msg.find("= 0.9, must be 1"), std::string::npos) << msg;

  GoalMix negative;
  negative.p_curgoal = -0.1;
  negative.p_trajgoal = 1.1;  // sums to 1, but neither is a probability
  msg = negative.check("actor_goals");
  EXPECT_EQ(msg.rfind("actor_goals: ", 0), 0u) << msg;
  EXPECT_NE(msg.find("p_curgoal"), std::string::npos) << msg;

  GoalMix nan = ok;
  nan.p_trajgoal = std::nan("");
  EXPECT_NE(nan.check("x"), "");
}

}  // namespace methods
}  // namespace pldm
