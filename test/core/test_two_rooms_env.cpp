// Two-Rooms geometry, rendering and both collision models against hand-computed cases
// (walls: border lines x, y in {4, 60}; middle wall faces x = 31 and 33; door rows y in [6, 14]).

#include "pldm/envs/two_rooms/env.h"

#include <fmt/format.h>
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

namespace pldm
{
namespace env
{
using Vec2 = Eigen::Vector2d;

class TwoRoomsTest : public ::testing::Test
{
protected:
  TwoRoomsGeometry g;
};

TEST_F(TwoRoomsTest, GeometryMatchesTheReference)
{
  EXPECT_EQ(g.img_size, 65);
  EXPECT_DOUBLE_EQ(g.borderLow(), 4);
  EXPECT_DOUBLE_EQ(g.borderHigh(), 60);
  EXPECT_DOUBLE_EQ(g.wallLeft(), 31);
  EXPECT_DOUBLE_EQ(g.wallRight(), 33);
  EXPECT_DOUBLE_EQ(g.doorBottom(), 6);
  EXPECT_DOUBLE_EQ(g.doorTop(), 14);
}

TEST_F(TwoRoomsTest, WallChannelPixels)
{
  const auto w = renderWalls(g);
  auto at = [&](int x, int y) { return static_cast<int>(w[static_cast<size_t>(y) * 65 + x]); };
  int count = 0;
  for (auto v : w)
  {
    ASSERT_TRUE(v == 0 || v == 255);
    count += v == 255;
  }
  EXPECT_EQ(count, 418);  // 9.9 % of 4225, as in the reference
  EXPECT_EQ(at(31, 30), 255);
  EXPECT_EQ(at(33, 30), 255);
  EXPECT_EQ(at(34, 30), 0);
  EXPECT_EQ(at(32, 10), 0);  // door
  EXPECT_EQ(at(32, 6), 0);   // door rows are 6..14 inclusive
  EXPECT_EQ(at(32, 14), 0);
  EXPECT_EQ(at(32, 5), 255);
  EXPECT_EQ(at(32, 15), 255);
  EXPECT_EQ(at(4, 30), 255);
  EXPECT_EQ(at(60, 20), 255);
  EXPECT_EQ(at(30, 4), 255);
  EXPECT_EQ(at(3, 30), 0);
  EXPECT_EQ(at(62, 62), 0);
}

TEST_F(TwoRoomsTest, DotIsATruncatedGaussian)
{
  std::vector<uint8_t> obs(2 * 65 * 65);
  renderObservation(g, Vec2(20.0, 30.0), obs.data());
  auto dot = [&](int x, int y) { return static_cast<int>(obs[static_cast<size_t>(y) * 65 + x]); };
  EXPECT_EQ(dot(20, 30), 255);
  EXPECT_EQ(dot(21, 30), 189);  // floor(255 exp(-1 / 3.38)) = floor(189.69)
  EXPECT_EQ(dot(20, 29), 189);
  EXPECT_EQ(dot(22, 30), 78);   // floor(255 exp(-4 / 3.38)) = floor(78.09)
  EXPECT_EQ(dot(21, 31), 141);  // floor(255 exp(-2 / 3.38)) = floor(141.11)
  EXPECT_EQ(dot(25, 30), 0);
  EXPECT_EQ(obs[65 * 65 + 30 * 65 + 31], 255);  // wall channel follows
  // Sub-pixel position: the peak is below 255 and the mass is centred on the true position.
  renderDot(g, Vec2(40.5, 20.25), obs.data());
  double sx = 0, sy = 0, m = 0;
  for (int y = 0; y < 65; ++y)
    for (int x = 0; x < 65; ++x)
    {
      const double v = obs[static_cast<size_t>(y) * 65 + x];
      sx += v * x, sy += v * y, m += v;
    }
  EXPECT_NEAR(sx / m, 40.5, 0.05);
  EXPECT_NEAR(sy / m, 20.25, 0.05);
  EXPECT_LT(*std::max_element(obs.begin(), obs.begin() + 65 * 65), 255);
}

TEST_F(TwoRoomsTest, RejectModelFreeMovesAndBorders)
{
  EXPECT_TRUE(stepReject(g, Vec2(10, 30), Vec2(1, 1)).isApprox(Vec2(11, 31)));
  EXPECT_TRUE(stepReject(g, Vec2(5, 30), Vec2(-1.5, 0)).isApprox(Vec2(5, 30)));    // crosses x = 4
  EXPECT_TRUE(stepReject(g, Vec2(30, 59.5), Vec2(0, 0.6)).isApprox(Vec2(30, 59.5)));  // crosses y = 60
  EXPECT_TRUE(stepReject(g, Vec2(20, 5), Vec2(0, -1.2)).isApprox(Vec2(20, 5)));    // vertical move into the top
}

TEST_F(TwoRoomsTest, RejectModelWallAndDoor)
{
  EXPECT_TRUE(stepReject(g, Vec2(30, 30), Vec2(1.5, 0)).isApprox(Vec2(30, 30)));     // into the wall slab
  EXPECT_TRUE(stepReject(g, Vec2(30, 30), Vec2(4.0, 0)).isApprox(Vec2(30, 30)));     // jumping over it
  EXPECT_TRUE(stepReject(g, Vec2(30, 10), Vec2(1.8, 0)).isApprox(Vec2(31.8, 10)));   // into the door
  EXPECT_TRUE(stepReject(g, Vec2(31.8, 10), Vec2(1.8, 0)).isApprox(Vec2(33.6, 10))); // out the other side
  EXPECT_TRUE(stepReject(g, Vec2(30, 10), Vec2(4.0, 1.0)).isApprox(Vec2(34, 11)));   // straight through the door
  EXPECT_TRUE(stepReject(g, Vec2(32, 13), Vec2(0, 1.5)).isApprox(Vec2(32, 13)));     // door lintel at y = 14
  EXPECT_TRUE(stepReject(g, Vec2(32, 7), Vec2(0.2, -1.5)).isApprox(Vec2(32, 7)));    // door sill at y = 6
  EXPECT_TRUE(stepReject(g, Vec2(29.5, 13.5), Vec2(2, 1.5)).isApprox(Vec2(29.5, 13.5)));  // enters face 31 at y = 14.6
}

TEST_F(TwoRoomsTest, SlideModelStopsAtTheContactPointWithJitterAwayFromTheWall)
{
  const int n = 4000;
  double mx = 0, my = 0;
  for (int s = 0; s < n; ++s)
  {
    Rng rng(s);
    const Vec2 q = stepSlide(g, Vec2(30, 30), Vec2(2, 0), rng);  // contact at (31, 30)
    ASSERT_LT(q.x(), 31.0);
    ASSERT_GE(q.x(), 4.0);
    mx += q.x();
    my += q.y();
  }
  // x = 31 - |N(0, 0.5^2)| has mean 31 - 0.5 sqrt(2 / pi) = 30.601; y = 30 + N(0, 0.5^2).
  EXPECT_NEAR(mx / n, 31.0 - 0.5 * std::sqrt(2.0 / M_PI), 0.02);
  EXPECT_NEAR(my / n, 30.0, 0.03);
}

TEST_F(TwoRoomsTest, SlideModelPurelyVerticalMoveIsFinite)
{
  // The reference computes the contact with slope dy/dx = inf here and returns NaN.
  for (int s = 0; s < 200; ++s)
  {
    Rng rng(s);
    const Vec2 q = stepSlide(g, Vec2(20, 5), Vec2(0, -2), rng);
    ASSERT_TRUE(std::isfinite(q.x()) && std::isfinite(q.y()));
    ASSERT_GT(q.y(), 4.0);
    ASSERT_NEAR(q.x(), 20.0, 3.0);
  }
  Rng rng(0);
  const Vec2 down = stepSlide(g, Vec2(40, 58), Vec2(0, 5), rng);
  EXPECT_TRUE(std::isfinite(down.x()));
  EXPECT_LT(down.y(), 60.0);
}

TEST_F(TwoRoomsTest, SlideModelDoorLintelAndFreePassage)
{
  for (int s = 0; s < 200; ++s)
  {
    Rng rng(s);
    const Vec2 q = stepSlide(g, Vec2(32, 13), Vec2(0, 2), rng);  // lintel contact (32, 14), jitter back down
    ASSERT_LE(q.y(), 14.0);
    ASSERT_NEAR(q.x(), 32.0, 3.0);
  }
  Rng rng(1);
  EXPECT_TRUE(stepSlide(g, Vec2(30, 10), Vec2(2, 0), rng).isApprox(Vec2(32, 10)));  // into the door, no contact
  EXPECT_TRUE(stepSlide(g, Vec2(10, 30), Vec2(1, -1), rng).isApprox(Vec2(11, 29)));
}

TEST_F(TwoRoomsTest, SlideModelCornerUsesTheNearerContact)
{
  // From (5, 30) moving (-3, -1): hits x = 4 at y = 29.67 (distance 1.05) before any horizontal wall.
  Rng rng(3);
  const Vec2 q = stepSlide(g, Vec2(5, 30), Vec2(-3, -1), rng);
  EXPECT_GT(q.x(), 4.0);
  EXPECT_NEAR(q.y(), 29.67, 2.5);
}

TEST_F(TwoRoomsTest, BatchedEnvMatchesSingleSteps)
{
  TwoRoomsEnv env(g, 3, CollisionModel::kReject, 0);
  BatchMatrix s(3, 2);
  s << 10, 30, 30, 30, 30, 10;
  env.reset(s);
  BatchMatrix a(3, 2);
  a << 1, 1, 1.5, 0, 1.8, 0;
  env.step(a);
  EXPECT_TRUE(env.states().row(0).isApprox(Eigen::RowVector2d(11, 31)));
  EXPECT_TRUE(env.states().row(1).isApprox(Eigen::RowVector2d(30, 30)));
  EXPECT_TRUE(env.states().row(2).isApprox(Eigen::RowVector2d(31.8, 10)));
  std::vector<uint8_t> obs(3 * env.observationSpec().size());
  env.render(obs.data());
  std::vector<uint8_t> single(env.observationSpec().size());
  renderObservation(g, Vec2(31.8, 10), single.data());
  EXPECT_TRUE(std::equal(single.begin(), single.end(), obs.begin() + 2 * single.size()));
}

// Golden draws: a slide into the middle wall, one into the top border and one into the bottom border, with seed
// 7. A change in the order of the jitter's draws (or of the random stream) fails here on any compiler.
TEST_F(TwoRoomsTest, SlideJitterDrawsArePinned)
{
  TwoRoomsEnv e(TwoRoomsGeometry(), 3, CollisionModel::kSlide, 7);
  BatchMatrix s(3, 2), a(3, 2);
  s << 28.0, 40.0, 40.0, 5.0, 20.0, 58.0;
  a << 6.0, 0.0, 0.0, -4.0, 0.0, 4.0;
  e.reset(s);
  e.step(a);
  const double golden[3][2] = {{30.764326346890385, 40.45026372600077},
                               {40.17666086152569, 4.1773942461964575},
                               {19.836638571683295, 59.305785121768032}};
  for (int i = 0; i < 3; ++i)
    for (int k = 0; k < 2; ++k)
      EXPECT_DOUBLE_EQ(e.states()(i, k), golden[i][k]) << "robot " << i << " axis " << k << ": "
                                                        << fmt::format("{:.17g}", e.states()(i, k));
}

TEST_F(TwoRoomsTest, EnvRejectsBadInput)
{
  TwoRoomsEnv env(g, 2, CollisionModel::kSlide, 0);
  BatchMatrix a(2, 2);
  a << 1, 0, NAN, 0;
  EXPECT_THROW(env.step(a), std::invalid_argument);
  EXPECT_THROW(env.step(BatchMatrix::Zero(3, 2)), std::invalid_argument);
  BatchMatrix s(2, 2);
  s << 10, 10, 32, 30;  // inside the wall
  EXPECT_THROW(env.reset(s), std::invalid_argument);
  s << 10, 10, 70, 30;  // outside the world
  EXPECT_THROW(env.reset(s), std::invalid_argument);
  EXPECT_THROW(TwoRoomsEnv(g, 0, CollisionModel::kSlide, 0), std::invalid_argument);
}

TEST_F(TwoRoomsTest, MediumLevelIsSeededAndInOppositeRooms)
{
  Rng a(7), b(7);
  int swapped = 0;
  for (int i = 0; i < 500; ++i)
  {
    const EpisodeSpec e = sampleEpisode(g, "medium", a);
    const EpisodeSpec f = sampleEpisode(g, "medium", b);
    ASSERT_TRUE(e.start.isApprox(f.start) && e.goal.isApprox(f.goal));
    ASSERT_EQ(roomOf(g, e.start.x()) * roomOf(g, e.goal.x()), -1);
    for (const Vec2& p : {e.start, e.goal})
    {
      ASSERT_GE(p.y(), 6.6 - 1e-9);
      ASSERT_LE(p.y(), 57.4 + 1e-9);
      ASSERT_TRUE((p.x() >= 6.6 - 1e-9 && p.x() <= 28.4 + 1e-9) || (p.x() >= 35.6 - 1e-9 && p.x() <= 57.4 + 1e-9));
    }
    swapped += e.start.x() > 32;
  }
  EXPECT_NEAR(swapped / 500.0, 0.5, 0.08);
  Rng c(1);
  const EpisodeSpec easy = sampleEpisode(g, "easy", c);
  EXPECT_TRUE((easy.start.x() >= 19 && easy.start.x() <= 27) || (easy.start.x() >= 37 && easy.start.x() <= 45));
  EXPECT_LE(easy.start.y(), 22.0);
  EXPECT_THROW(sampleEpisode(g, "hard", c), std::invalid_argument);
}

}  // namespace env
}  // namespace pldm
