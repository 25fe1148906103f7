#include "pldm/envs/two_rooms/env.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <optional>
#include <stdexcept>

namespace pldm
{
namespace env
{
namespace
{
using Vec2 = Eigen::Vector2d;

double sign(double v)
{
  return (v > 0.0) - (v < 0.0);
}

/// Crossing of the segment p -> q with the vertical line x = wx, parametric so that dx == 0 is defined.
double crossingY(const Vec2& p, const Vec2& q, double wx)
{
  const double dx = q.x() - p.x();
  if (dx == 0.0)
    return p.y();  // the segment lies on the line: first contact is the start
  return p.y() + (wx - p.x()) * (q.y() - p.y()) / dx;
}

/// Crossing of p -> q with the horizontal line y = wy (the reference's NaN case is dy/dx = inf here).
double crossingX(const Vec2& p, const Vec2& q, double wy)
{
  const double dy = q.y() - p.y();
  if (dy == 0.0)
    return p.x();
  return p.x() + (wy - p.y()) * (q.x() - p.x()) / dy;
}

/// Reference `check_vertical_wall_intersect`: touching counts as crossing (sign product <= 0.1).
std::optional<Vec2> verticalIntersect(const Vec2& p, const Vec2& q, double wx, bool has_hole, double hole_lo,
                                      double hole_hi)
{
  if (sign(p.x() - wx) * sign(q.x() - wx) > 0.1)
    return std::nullopt;
  const double y = crossingY(p, q, wx);
  if (!has_hole || y < hole_lo || y > hole_hi)
    return Vec2(wx, y);
  return std::nullopt;
}

std::optional<Vec2> horizontalIntersect(const Vec2& p, const Vec2& q, double wy)
{
  if (sign(p.y() - wy) * sign(q.y() - wy) > 0.1)
    return std::nullopt;
  return Vec2(crossingX(p, q, wy), wy);
}

double cross2(const Vec2& v, const Vec2& w)
{
  return v.x() * w.y() - v.y() * w.x();
}

/// Strict segment intersection (reference `segments_intersect`).
bool segmentsIntersect(const Vec2& a0, const Vec2& a1, const Vec2& b0, const Vec2& b1)
{
  const Vec2 da = a1 - a0;
  const Vec2 db = b1 - b0;
  const bool ia = cross2(da, b0 - a0) * cross2(da, b1 - a0) < 0.0;
  const bool ib = cross2(db, a0 - b0) * cross2(db, a1 - b0) < 0.0;
  return ia && ib;
}
}  // namespace

const Params<TwoRoomsGeometry>& TwoRoomsGeometry::params()
{
  using G = TwoRoomsGeometry;
  static const auto table =
      Params<G>()
          .add("img_size", &G::img_size, 65, 16, 1024, "image side, px (the paper says 64; the reference uses 65)")
          .add("border_wall_loc", &G::border_wall_loc, 5, 1, 512,
               "border lines sit at border_wall_loc - 1 and img_size - border_wall_loc")
          .add("wall_x", &G::wall_x, 32, 1, 1023, "centre column of the middle wall")
          .add("wall_width", &G::wall_width, 3, 1, 64, "wall thickness, px: faces at wall_x -/+ wall_width / 2")
          .add("door_y", &G::door_y, 10, 1, 1023, "door centre row")
          .add("door_space", &G::door_space, 4, 1, 512,
               "door half-height: the opening is [door_y - door_space, door_y + door_space]")
          .add("dot_std", &G::dot_std, 1.3, 0.1, 20.0, "sigma of the rendered Gaussian agent dot, px");
  return table;
}

TwoRoomsGeometry TwoRoomsGeometry::fromConfig(const ConfigNode& node)
{
  TwoRoomsGeometry g = params().make(node);
  g.validate(node.source());
  return g;
}

nlohmann::json TwoRoomsGeometry::toJson() const { return params().toJson(*this); }

TwoRoomsGeometry TwoRoomsGeometry::fromJson(const nlohmann::json& j)
{
  TwoRoomsGeometry g = params().makeJson(j, "geometry in dataset metadata");
  g.validate("geometry in dataset metadata");
  return g;
}

void TwoRoomsGeometry::validate(const std::string& source) const
{
  auto bad = [&](const std::string& what) { throw ConfigError(fmt::format("{}: invalid two_rooms geometry: {}", source, what)); };
  if (borderLow() + 2 >= borderHigh())
    bad(fmt::format("border lines {} and {} leave no free space", borderLow(), borderHigh()));
  if (wallLeft() <= borderLow() + 1 || wallRight() >= borderHigh() - 1)
    bad(fmt::format("wall faces [{}, {}] must lie strictly inside the borders ({}, {})", wallLeft(), wallRight(),
                    borderLow(), borderHigh()));
  if (doorBottom() <= borderLow() || doorTop() >= borderHigh())
    bad(fmt::format("door [{}, {}] must lie strictly inside the borders ({}, {})", doorBottom(), doorTop(),
                    borderLow(), borderHigh()));
}

CollisionModel collisionModelFromString(const std::string& s)
{
  if (s == "slide")
    return CollisionModel::kSlide;
  if (s == "reject")
    return CollisionModel::kReject;
  throw std::invalid_argument(fmt::format("unknown collision model `{}` (expected slide or reject)", s));
}

std::string toString(CollisionModel m)
{
  return m == CollisionModel::kSlide ? "slide" : "reject";
}

Vec2 stepSlide(const TwoRoomsGeometry& g, const Vec2& p, const Vec2& a, Rng& rng)
{
  const Vec2 q = p + a;
  const double lwc = g.wallLeft(), rwc = g.wallRight();
  const double door_bot = g.doorBottom(), door_top = g.doorTop();

  // 1. The door's lintel and sill (the wall's short horizontal faces): stop there, jitter back into the door.
  if (q.y() - p.y() > 0 && q.y() > door_top && p.y() < door_top)
  {
    const double x = crossingX(p, q, door_top);
    if (lwc <= x && x <= rwc)
    {
      // y is drawn before x: the order GCC has always used for these two arguments, sequenced
      // so that every compiler draws alike (C++ leaves the order of arguments unspecified).
      const double ny = rng.normal() * 0.5;
      Vec2 noise(rng.normal() * 0.5, ny);
      noise.y() = -std::fabs(noise.y());
      return Vec2(x, door_top) + noise;
    }
  }
  if (q.y() - p.y() < 0 && q.y() < door_bot && p.y() > door_bot)
  {
    const double x = crossingX(p, q, door_bot);
    if (lwc <= x && x <= rwc)
    {
      const double ny = rng.normal() * 0.5;  // y before x, as above
      Vec2 noise(rng.normal() * 0.5, ny);
      noise.y() = std::fabs(noise.y());
      return Vec2(x, door_bot) + noise;
    }
  }

  // 2. The four walls of the current room (the middle wall's faces have the door hole).
  double left_wall = g.borderLow(), right_wall = g.borderHigh();
  bool left_hole = false, right_hole = false;
  if (g.wall_x > p.x())
  {
    right_wall = lwc;
    right_hole = true;
  }
  else
  {
    left_wall = rwc;
    left_hole = true;
  }
  const double top_wall = g.borderLow(), bot_wall = g.borderHigh();

  std::optional<Vec2> vi = verticalIntersect(p, q, left_wall, left_hole, door_bot, door_top);
  if (!vi)
    vi = verticalIntersect(p, q, right_wall, right_hole, door_bot, door_top);
  std::optional<Vec2> hi = horizontalIntersect(p, q, top_wall);
  if (!hi)
    hi = horizontalIntersect(p, q, bot_wall);

  // Noise is drawn in the reference's order: vertical first, then horizontal.
  Vec2 v_noise, h_noise;
  if (vi)
  {
    const double ny = rng.normal() * 0.5;  // y before x, as above
    v_noise = Vec2(rng.normal() * 0.5, ny);
    v_noise.x() = std::fabs(v_noise.x()) * sign(p.x() - vi->x());
  }
  if (hi)
  {
    const double ny = rng.normal() * 0.5;  // y before x, as above
    h_noise = Vec2(rng.normal() * 0.5, ny);
    h_noise.y() = std::fabs(h_noise.y()) * sign(p.y() - hi->y());
  }

  Vec2 contact, noise;
  if (vi && hi)
  {
    if ((p - *vi).norm() < (p - *hi).norm())
    {
      contact = *vi;
      noise = v_noise;
    }
    else
    {
      contact = *hi;
      noise = h_noise;
    }
  }
  else if (vi)
  {
    contact = *vi;
    noise = v_noise;
  }
  else if (hi)
  {
    contact = *hi;
    noise = h_noise;
  }
  else
  {
    return q;
  }

  // 3. Jittered contact, kept inside the room, pushed 0.3 px off any wall it lands on.
  Vec2 r = contact + noise;
  r.x() = std::clamp(r.x(), left_wall, right_wall);
  r.y() = std::clamp(r.y(), top_wall, bot_wall);
  if (r.x() <= left_wall)
    r.x() = left_wall + 0.3;
  if (r.x() >= right_wall)
    r.x() = right_wall - 0.3;
  if (r.y() <= top_wall)
    r.y() = top_wall + 0.3;
  if (r.y() >= bot_wall)
    r.y() = bot_wall - 0.3;
  return r;
}

bool moveBlocked(const TwoRoomsGeometry& g, const Vec2& p, const Vec2& a)
{
  const Vec2 q = p + a;
  const double lo = g.borderLow(), hi = g.borderHigh();
  // Border lines: touching or crossing rejects the move.
  if (sign(p.x() - lo) * sign(q.x() - lo) <= 0 || sign(p.x() - hi) * sign(q.x() - hi) <= 0 ||
      sign(p.y() - lo) * sign(q.y() - lo) <= 0 || sign(p.y() - hi) * sign(q.y() - hi) <= 0)
    return true;

  const double wl = g.wallLeft(), wr = g.wallRight();
  const double door_bot = g.doorBottom(), door_top = g.doorTop();
  // The door's lintel/sill segments, crossed while moving up/down (reference `check_wall_width_intersection`).
  const double dy = q.y() - p.y();
  if ((dy > 0 && segmentsIntersect(p, q, Vec2(wl, door_top), Vec2(wr, door_top))) ||
      (dy < 0 && segmentsIntersect(p, q, Vec2(wl, door_bot), Vec2(wr, door_bot))))
    return true;

  // Entering, leaving or jumping over the wall slab (reference `check_wall_intersection`)...
  const bool cur_r = p.x() <= wr, next_r = q.x() <= wr;
  const bool cur_l = p.x() >= wl, next_l = q.x() >= wl;
  const bool inside = (cur_r && cur_l) != (next_r && next_l);
  const bool across = (cur_r != next_r) && (cur_l != next_l);
  if (!(inside || across))
    return false;
  // ...is allowed only through the door (reference `check_pass_through_door`): every face crossed strictly
  // must be crossed at a door height. dx != 0 here because the slab test needs x to change.
  auto face_ok = [&](double fx) {
    if (sign(fx - p.x()) * sign(fx - q.x()) < 0)
    {
      const double y = crossingY(p, q, fx);
      return door_bot <= y && y <= door_top;
    }
    return true;
  };
  return !(face_ok(wl) && face_ok(wr));
}

Vec2 stepReject(const TwoRoomsGeometry& g, const Vec2& p, const Vec2& a)
{
  return moveBlocked(g, p, a) ? p : Vec2(p + a);
}

void renderDot(const TwoRoomsGeometry& g, const Vec2& p, uint8_t* out)
{
  const int n = g.img_size;
  std::memset(out, 0, static_cast<size_t>(n) * n);
  if (!std::isfinite(p.x()) || !std::isfinite(p.y()))
    return;
  // Beyond 5 sigma the value 255*exp(-12.5) truncates to 0, so only a small window is computed.
  const int r = static_cast<int>(std::ceil(5.0 * g.dot_std));
  const int x0 = std::max(0, static_cast<int>(std::floor(p.x())) - r);
  const int x1 = std::min(n - 1, static_cast<int>(std::ceil(p.x())) + r);
  const int y0 = std::max(0, static_cast<int>(std::floor(p.y())) - r);
  const int y1 = std::min(n - 1, static_cast<int>(std::ceil(p.y())) + r);
  // float32 arithmetic in the reference's order (norm, square, divide, exp, scale) so truncation matches it.
  const float px = static_cast<float>(p.x()), py = static_cast<float>(p.y());
  const float denom = 2.0f * static_cast<float>(g.dot_std) * static_cast<float>(g.dot_std);
  for (int y = y0; y <= y1; ++y)
  {
    for (int x = x0; x <= x1; ++x)
    {
      const float dx = static_cast<float>(x) - px, dy = static_cast<float>(y) - py;
      const float d = std::sqrt(dx * dx + dy * dy);
      float v = std::exp(-(d * d) / denom) * 255.0f;
      v = std::min(255.0f, std::max(0.0f, v));
      out[static_cast<size_t>(y) * n + x] = static_cast<uint8_t>(v);
    }
  }
}

std::vector<uint8_t> renderWalls(const TwoRoomsGeometry& g)
{
  const int n = g.img_size;
  std::vector<uint8_t> img(static_cast<size_t>(n) * n, 0);
  const int wl = static_cast<int>(g.wallLeft()), wr = static_cast<int>(g.wallRight());
  for (int y = 0; y < n; ++y)
  {
    const bool in_door = g.doorBottom() <= y && y <= g.doorTop();
    for (int x = wl; x <= wr; ++x)
      if (!in_door)
        img[static_cast<size_t>(y) * n + x] = 255;
  }
  const int lo = static_cast<int>(g.borderLow()), hi = static_cast<int>(g.borderHigh());
  for (int i = 0; i < n; ++i)
  {
    img[static_cast<size_t>(i) * n + lo] = 255;
    img[static_cast<size_t>(i) * n + hi] = 255;
    img[static_cast<size_t>(lo) * n + i] = 255;
    img[static_cast<size_t>(hi) * n + i] = 255;
  }
  return img;
}

void renderObservation(const TwoRoomsGeometry& g, const Vec2& p, uint8_t* out)
{
  const size_t plane = static_cast<size_t>(g.img_size) * g.img_size;
  renderDot(g, p, out);
  const std::vector<uint8_t> walls = renderWalls(g);
  std::memcpy(out + plane, walls.data(), plane);
}

int roomOf(const TwoRoomsGeometry& g, double x)
{
  if (x < g.wallLeft())
    return -1;
  if (x > g.wallRight())
    return 1;
  return 0;
}

EpisodeSpec sampleEpisode(const TwoRoomsGeometry& g, const std::string& level, Rng& rng, int easy_span_steps,
                          double step_mean)
{
  const double pad = 2.0 * g.dot_std;
  const double border_pad = g.borderLow() + pad;
  double sx0, sx1, gx0, gx1, y0, y1;
  if (level == "medium")
  {
    sx0 = border_pad;
    sx1 = g.wallLeft() - pad;
    gx0 = g.wallRight() + pad;
    gx1 = g.img_size - 1 - border_pad;
    y0 = border_pad;
    y1 = g.img_size - 1 - border_pad;
  }
  else if (level == "easy")
  {
    const double span = easy_span_steps * step_mean;
    const double far = std::ceil(span * 3.0 / 4.0), near = std::ceil(span / 4.0);
    sx0 = g.wallLeft() - far;
    sx1 = g.wallLeft() - near;
    gx0 = g.wallRight() + near;
    gx1 = g.wallRight() + far;
    y0 = std::max(g.door_y - far, border_pad);
    y1 = std::min(g.door_y + far, g.img_size - 1 - border_pad);
    if (sx0 <= border_pad || gx1 >= g.img_size - 1 - border_pad)
      throw std::invalid_argument(fmt::format("level easy: span {} steps does not fit between wall and border", span));
  }
  else
  {
    throw std::invalid_argument(fmt::format("unknown Two-Rooms level `{}` (expected medium or easy)", level));
  }
  // Draw order follows the reference: start x, goal x, start y, goal y, then the 50 % side swap.
  double sx = rng.uniform(sx0, sx1);
  double gx = rng.uniform(gx0, gx1);
  const double sy = rng.uniform(y0, y1);
  const double gy = rng.uniform(y0, y1);
  if (rng.uniform() < 0.5)
    std::swap(sx, gx);
  return {Vec2(sx, sy), Vec2(gx, gy)};
}

TwoRoomsEnv::TwoRoomsEnv(const TwoRoomsGeometry& geometry, int num_envs, CollisionModel collision, uint64_t seed)
  : geometry_(geometry), num_envs_(num_envs), collision_(collision), rng_(seed), positions_(num_envs, 2)
{
  if (num_envs <= 0)
    throw std::invalid_argument(fmt::format("TwoRoomsEnv: num_envs must be positive, got {}", num_envs));
  geometry_.validate();
  walls_ = renderWalls(geometry_);
  const double c = 0.5 * (geometry_.borderLow() + geometry_.wallLeft());
  positions_.col(0).setConstant(c);
  positions_.col(1).setConstant(0.5 * (geometry_.borderLow() + geometry_.borderHigh()));
}

ObservationSpec TwoRoomsEnv::observationSpec() const
{
  return {2, geometry_.img_size, geometry_.img_size};
}

void TwoRoomsEnv::reset(const BatchMatrix& states)
{
  if (states.rows() != num_envs_ || states.cols() != 2)
    throw std::invalid_argument(fmt::format("TwoRoomsEnv::reset: expected a {}x2 state matrix, got {}x{}", num_envs_,
                                            states.rows(), states.cols()));
  for (int i = 0; i < num_envs_; ++i)
  {
    const double x = states(i, 0), y = states(i, 1);
    if (!std::isfinite(x) || !std::isfinite(y))
      throw std::invalid_argument(fmt::format("TwoRoomsEnv::reset: env {} has a non-finite state ({}, {})", i, x, y));
    if (x <= geometry_.borderLow() || x >= geometry_.borderHigh() || y <= geometry_.borderLow() ||
        y >= geometry_.borderHigh())
      throw std::invalid_argument(fmt::format("TwoRoomsEnv::reset: env {} state ({}, {}) is outside the free box ({}, {})",
                                              i, x, y, geometry_.borderLow(), geometry_.borderHigh()));
    if (roomOf(geometry_, x) == 0 && (y < geometry_.doorBottom() || y > geometry_.doorTop()))
      throw std::invalid_argument(fmt::format("TwoRoomsEnv::reset: env {} state ({}, {}) is inside the wall", i, x, y));
  }
  positions_ = states;
}

void TwoRoomsEnv::step(const BatchMatrix& actions)
{
  if (actions.rows() != num_envs_ || actions.cols() != 2)
    throw std::invalid_argument(fmt::format("TwoRoomsEnv::step: expected a {}x2 action matrix, got {}x{}", num_envs_,
                                            actions.rows(), actions.cols()));
  for (int i = 0; i < num_envs_; ++i)
    if (!std::isfinite(actions(i, 0)) || !std::isfinite(actions(i, 1)))
      throw std::invalid_argument(fmt::format("TwoRoomsEnv::step: env {} got a non-finite action ({}, {})", i,
                                              actions(i, 0), actions(i, 1)));
  for (int i = 0; i < num_envs_; ++i)
  {
    const Vec2 p = positions_.row(i).transpose();
    const Vec2 a = actions.row(i).transpose();
    const Vec2 q = collision_ == CollisionModel::kSlide ? stepSlide(geometry_, p, a, rng_) : stepReject(geometry_, p, a);
    positions_.row(i) = q.transpose();
  }
}

void TwoRoomsEnv::render(uint8_t* out) const
{
  const size_t plane = static_cast<size_t>(geometry_.img_size) * geometry_.img_size;
  for (int i = 0; i < num_envs_; ++i)
  {
    uint8_t* o = out + static_cast<size_t>(i) * 2 * plane;
    renderDot(geometry_, positions_.row(i).transpose(), o);
    std::memcpy(o + plane, walls_.data(), plane);
  }
}

TwoRoomsGeometry trainedGeometry(const nlohmann::json& checkpoint_config)
{
  if (checkpoint_config.contains("geometry"))
    return TwoRoomsGeometry::fromJson(checkpoint_config.at("geometry"));
  return TwoRoomsGeometry();
}

}  // namespace env
}  // namespace pldm
