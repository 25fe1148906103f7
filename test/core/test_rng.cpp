#include "pldm/common/rng.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

namespace pldm
{
TEST(Rng, DeterministicForASeedAndDistinctAcrossStreams)
{
  Rng a(42), b(42), c = Rng::derive(42, 1);
  for (int i = 0; i < 100; ++i)
    EXPECT_EQ(a.nextU64(), b.nextU64());
  Rng d(42);
  EXPECT_NE(d.nextU64(), c.nextU64());
}

TEST(Rng, UniformAndNormalMoments)
{
  Rng r(1);
  const int n = 200000;
  double s = 0, s2 = 0, u = 0;
  for (int i = 0; i < n; ++i)
  {
    const double x = r.normal();
    s += x;
    s2 += x * x;
    u += r.uniform();
  }
  EXPECT_NEAR(s / n, 0.0, 0.01);
  EXPECT_NEAR(s2 / n, 1.0, 0.02);
  EXPECT_NEAR(u / n, 0.5, 0.005);
  for (int i = 0; i < 1000; ++i)
  {
    const auto k = r.uniformInt(1, 6);
    ASSERT_GE(k, 1);
    ASSERT_LE(k, 6);
  }
}

TEST(Rng, TruncatedNormalStaysInBoundsWithTheRightMean)
{
  Rng r(2);
  const int n = 100000;
  double s = 0;
  for (int i = 0; i < n; ++i)
  {
    const double x = r.truncatedNormal(1.0, 0.4, 0.2, 1.8);
    ASSERT_GE(x, 0.2);
    ASSERT_LE(x, 1.8);
    s += x;
  }
  EXPECT_NEAR(s / n, 1.0, 0.005);  // symmetric truncation keeps the mean
  // Asymmetric: TruncNormal(0, 1, [0, inf)) has mean sqrt(2/pi).
  s = 0;
  for (int i = 0; i < n; ++i)
    s += r.truncatedNormal(0.0, 1.0, 0.0, 50.0);
  EXPECT_NEAR(s / n, std::sqrt(2.0 / M_PI), 0.01);
}

TEST(Rng, VonMisesMeanResultantLength)
{
  // E[cos(theta)] = I1(kappa) / I0(kappa); for kappa = 5 it is 0.893425.
  Rng r(3);
  const int n = 200000;
  double c = 0, s = 0;
  for (int i = 0; i < n; ++i)
  {
    const double t = r.vonMises(0.0, 5.0);
    c += std::cos(t);
    s += std::sin(t);
  }
  EXPECT_NEAR(c / n, 0.893425, 0.003);
  EXPECT_NEAR(s / n, 0.0, 0.005);
  // kappa = 1e-6 is the reference's "uniform random" generator: no preferred direction.
  c = 0;
  for (int i = 0; i < n; ++i)
    c += std::cos(r.vonMises(0.0, 1e-6));
  EXPECT_NEAR(c / n, 0.0, 0.01);
}

TEST(Rng, StateRoundTripContinuesTheStream)
{
  Rng a(7);
  for (int k = 0; k < 5; ++k)
    a.normal();  // leaves a spare normal behind
  Rng b(123);
  b.setState(a.state());
  for (int k = 0; k < 100; ++k)
  {
    ASSERT_EQ(a.normal(), b.normal()) << k;
    ASSERT_EQ(a.nextU64(), b.nextU64()) << k;
  }
  EXPECT_THROW(b.setState("not a state"), std::invalid_argument);
}
}  // namespace pldm
