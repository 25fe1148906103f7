#include "pldm/envs/point_maze/render.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <stdexcept>

namespace pldm
{
namespace env
{
double MazeCameraConfig::cropFovyDeg() const
{
  const double half = std::tan(fovy_deg * M_PI / 360.0) * crop / full_size;
  return 2.0 * std::atan(half) * 180.0 / M_PI;
}

double MazeCameraConfig::focalPx() const
{
  return 0.5 * full_size / std::tan(fovy_deg * M_PI / 360.0);
}

void MazeCameraConfig::validate(const std::string& source) const
{
  auto bad = [&](const std::string& what) { throw ConfigError(fmt::format("{}: {}", source, what)); };
  if (crop < 8 || crop > full_size)
    bad(fmt::format("crop = {} must be in [8, full_size = {}]", crop, full_size));
  if ((full_size - crop) % 2 != 0)
    bad(fmt::format("full_size - crop = {} must be even (the reference's centre crop has an integral offset)",
                    full_size - crop));
  if (out < 4 || out > crop)
    bad(fmt::format("out = {} must be in [4, crop = {}]", out, crop));
  if (!(fovy_deg > 1.0 && fovy_deg < 170.0))
    bad(fmt::format("fovy_deg = {} must be in (1, 170)", fovy_deg));
  if (!(distance >= 0.0 && distance < 1000.0))
    bad(fmt::format("distance = {} must be in [0, 1000) (0 = model extent)", distance));
  if (offsamples < 0 || offsamples > 16)
    bad(fmt::format("offsamples = {} must be in [0, 16]", offsamples));
  if (sprite_phases < 1 || sprite_phases > 16)
    bad(fmt::format("sprite_phases = {} must be in [1, 16]", sprite_phases));
}

const Params<MazeCameraConfig>& MazeCameraConfig::params()
{
  using C = MazeCameraConfig;
  static const auto table =
      Params<C>()
          .add("full_size", &C::full_size, 500, 8, 4096, "the reference's offscreen frame size, px")
          .add("crop", &C::crop, 346, 8, 4096,
               "centre crop, px; of the same parity as full_size (an integral offset)")
          .add("out", &C::out, 64, 4, 1024, "observation side, px")
          .add("fovy_deg", &C::fovy_deg, 45.0, 1.0, 170.0, "vertical field of view of the full frame (MuJoCo's default)")
          .add("lookat_x", &C::lookat_x, 3.5, -100.0, 100.0, "world x at the image centre (the 6 x 6 grid's centre)")
          .add("lookat_y", &C::lookat_y, 3.5, -100.0, 100.0, "world y at the image centre")
          .add("distance", &C::distance, 0.0, 0.0, 999.0,
               "camera distance; 0 = the compiled model's stat.extent (what mujoco_py uses)")
          .add("offsamples", &C::offsamples, 4, 0, 16,
               "MSAA samples of MuJoCo's offscreen buffer (MuJoCo's and mujoco_py's default 4)")
          .add("sprite_phases", &C::sprite_phases, 4, 1, 16,
               "fast renderer: sub-pixel phases per axis of the pre-rendered agent sprite");
  return table;
}

MazeCameraConfig MazeCameraConfig::fromConfig(const ConfigNode& n)
{
  MazeCameraConfig c = params().make(n);
  c.validate(n.source() + ": render");
  return c;
}

nlohmann::json MazeCameraConfig::toJson() const { return params().toJson(*this); }

MazeCameraConfig MazeCameraConfig::fromJson(const nlohmann::json& j)
{
  MazeCameraConfig c = params().makeJson(j, "maze camera (json)");
  c.validate("maze camera (json)");
  return c;
}

void projectToCrop(const MazeCameraConfig& cam, double distance, double x, double y, double z, double* u, double* v)
{
  // Camera straight above the lookat point; image right = +x, image up = +y (free camera, azimuth 90).
  const double f = cam.focalPx();
  const double depth = distance - z;
  *u = 0.5 * cam.crop + f * (x - cam.lookat_x) / depth;
  *v = 0.5 * cam.crop - f * (y - cam.lookat_y) / depth;
}

// ------------------------------------------------------------------------------------------------------------
PilBilinearResampler::PilBilinearResampler(int in_size, int out_size) : in_(in_size), out_(out_size)
{
  if (in_size < 1 || out_size < 1)
    throw std::invalid_argument(fmt::format("PilBilinearResampler: sizes {} -> {} must be positive", in_size, out_size));
  const double scale = static_cast<double>(in_size) / out_size;
  const double filterscale = std::max(scale, 1.0);
  const double support = 1.0 * filterscale;  // the triangle filter's support is 1
  ksize_ = static_cast<int>(std::ceil(support)) * 2 + 1;
  bounds_.assign(2 * out_size, 0);
  taps_.assign(static_cast<size_t>(out_size) * ksize_, 0);
  std::vector<double> w(ksize_);
  for (int o = 0; o < out_size; ++o)
  {
    const double center = (o + 0.5) * scale;
    int lo = static_cast<int>(center - support + 0.5);
    lo = std::max(lo, 0);
    int hi = static_cast<int>(center + support + 0.5);
    hi = std::min(hi, in_size);
    const int n = hi - lo;
    double sum = 0.0;
    for (int k = 0; k < n; ++k)
    {
      const double x = std::abs((k + lo - center + 0.5) / filterscale);
      w[k] = x < 1.0 ? 1.0 - x : 0.0;
      sum += w[k];
    }
    for (int k = 0; k < n; ++k)
    {
      const double c = sum != 0.0 ? w[k] / sum : 0.0;
      const double scaled = c * (1 << kPrecisionBits);
      taps_[o * ksize_ + k] = static_cast<int32_t>(c < 0 ? -0.5 + scaled : 0.5 + scaled);
    }
    bounds_[2 * o] = lo;
    bounds_[2 * o + 1] = n;
  }
}

uint8_t PilBilinearResampler::horizontalAt(const uint8_t* in_row, int channels, int oc, int ch) const
{
  int64_t acc = int64_t(1) << (kPrecisionBits - 1);
  const int lo = bounds_[2 * oc];
  const int n = bounds_[2 * oc + 1];
  const int32_t* t = &taps_[oc * ksize_];
  const uint8_t* p = in_row + lo * channels + ch;
  for (int k = 0; k < n; ++k)
    acc += static_cast<int64_t>(p[k * channels]) * t[k];
  return clip8(acc);
}

void PilBilinearResampler::horizontalRow(const uint8_t* in_row, int channels, uint8_t* out_row) const
{
  for (int oc = 0; oc < out_; ++oc)
    for (int ch = 0; ch < channels; ++ch)
      out_row[oc * channels + ch] = horizontalAt(in_row, channels, oc, ch);
}

void PilBilinearResampler::resize(const uint8_t* in_hwc, int channels, uint8_t* out_chw) const
{
  std::vector<uint8_t> inter(static_cast<size_t>(in_) * out_ * channels);
  for (int r = 0; r < in_; ++r)
    horizontalRow(in_hwc + static_cast<size_t>(r) * in_ * channels, channels, &inter[static_cast<size_t>(r) * out_ * channels]);
  for (int ch = 0; ch < channels; ++ch)
    for (int orow = 0; orow < out_; ++orow)
      for (int oc = 0; oc < out_; ++oc)
        out_chw[(static_cast<size_t>(ch) * out_ + orow) * out_ + oc] =
            verticalAt(orow, [&](int r) { return inter[(static_cast<size_t>(r) * out_ + oc) * channels + ch]; });
}

// ------------------------------------------------------------------------------------------------------------
void MazeBackground::finalize(const PilBilinearResampler& rs)
{
  if (static_cast<int>(rgb.size()) != size * size * 3 || rs.inSize() != size)
    throw std::invalid_argument(fmt::format("MazeBackground: rgb holds {} bytes for size {} (resampler input {})",
                                            rgb.size(), size, rs.inSize()));
  const int out = rs.outSize();
  horizontal.assign(static_cast<size_t>(size) * out * 3, 0);
  for (int r = 0; r < size; ++r)
    rs.horizontalRow(&rgb[static_cast<size_t>(r) * size * 3], 3, &horizontal[static_cast<size_t>(r) * out * 3]);
  frame.assign(static_cast<size_t>(3) * out * out, 0);
  for (int ch = 0; ch < 3; ++ch)
    for (int orow = 0; orow < out; ++orow)
      for (int oc = 0; oc < out; ++oc)
        frame[(static_cast<size_t>(ch) * out + orow) * out + oc] =
            rs.verticalAt(orow, [&](int r) { return horizontal[(static_cast<size_t>(r) * out + oc) * 3 + ch]; });
}

FastMazeRenderer::FastMazeRenderer(const MazeCameraConfig& cam, std::shared_ptr<const MazeSprite> sprite)
  : cam_(cam), sprite_(std::move(sprite)), resampler_(cam.crop, cam.out)
{
  cam_.validate();
  if (!sprite_ || sprite_->phases < 1 ||
      static_cast<int>(sprite_->table.size()) != sprite_->phases * sprite_->phases)
    throw std::invalid_argument("FastMazeRenderer: the sprite is missing or has an inconsistent phase table");
}

FastMazeRenderer::Placement FastMazeRenderer::place(double qx, double qy) const
{
  double u, v;
  projectToCrop(cam_, sprite_->distance, qx + 1.2, qy + 1.2, 0.0, &u, &v);
  const double fu = std::floor(u), fv = std::floor(v);
  const int P = sprite_->phases;
  const int pu = std::min(P - 1, static_cast<int>((u - fu) * P));
  const int pv = std::min(P - 1, static_cast<int>((v - fv) * P));
  Placement p;
  p.phase = &sprite_->table[pv * P + pu];
  p.x0 = static_cast<int>(fu) + p.phase->left;
  p.y0 = static_cast<int>(fv) + p.phase->top;
  return p;
}

void FastMazeRenderer::compositeHiRes(const MazeBackground& bg, double qx, double qy, uint8_t* rgb) const
{
  const int S = bg.size;
  std::memcpy(rgb, bg.rgb.data(), bg.rgb.size());
  const Placement p = place(qx, qy);
  const auto& ph = *p.phase;
  for (int r = 0; r < ph.height; ++r)
  {
    const int y = p.y0 + r;
    if (y < 0 || y >= S)
      continue;
    for (int c = 0; c < ph.width; ++c)
    {
      const int x = p.x0 + c;
      const int k = r * ph.width + c;
      if (x < 0 || x >= S || !ph.mask[k] || !(ph.depth[k] < bg.depth[static_cast<size_t>(y) * S + x]))
        continue;
      std::memcpy(rgb + (static_cast<size_t>(y) * S + x) * 3, &ph.rgb[k * 3], 3);
    }
  }
}

void FastMazeRenderer::render(const MazeBackground& bg, double qx, double qy, uint8_t* out) const
{
  const int S = bg.size, O = cam_.out;
  if (S != cam_.crop || static_cast<int>(bg.frame.size()) != 3 * O * O)
    throw std::invalid_argument(fmt::format("FastMazeRenderer: background of size {} does not match the camera "
                                            "(crop {}, out {}); was it finalize()d?",
                                            S, cam_.crop, O));
  if (!std::isfinite(qx) || !std::isfinite(qy))
    throw std::invalid_argument(fmt::format("FastMazeRenderer: non-finite agent position ({}, {})", qx, qy));
  std::memcpy(out, bg.frame.data(), bg.frame.size());
  const Placement p = place(qx, qy);
  const auto& ph = *p.phase;
  const int bx0 = std::max(p.x0, 0), bx1 = std::min(p.x0 + ph.width, S);
  const int by0 = std::max(p.y0, 0), by1 = std::min(p.y0 + ph.height, S);
  if (bx0 >= bx1 || by0 >= by1)
    return;
  // Output columns / rows whose filter support overlaps the patch; everything else keeps the background.
  std::vector<int> cols, rows;
  for (int o = 0; o < O; ++o)
  {
    const int lo = resampler_.first(o), hi = lo + resampler_.count(o);
    if (lo < bx1 && hi > bx0)
      cols.push_back(o);
    if (lo < by1 && hi > by0)
      rows.push_back(o);
  }
  // Composite the patch rows at full width, then redo their horizontal pass for the affected columns.
  const int nr = by1 - by0, nc = static_cast<int>(cols.size());
  std::vector<uint8_t> row(static_cast<size_t>(S) * 3);
  std::vector<uint8_t> inter(static_cast<size_t>(nr) * nc * 3);
  for (int y = by0; y < by1; ++y)
  {
    std::memcpy(row.data(), &bg.rgb[static_cast<size_t>(y) * S * 3], row.size());
    const int r = y - p.y0;
    for (int x = bx0; x < bx1; ++x)
    {
      const int k = r * ph.width + (x - p.x0);
      if (ph.mask[k] && ph.depth[k] < bg.depth[static_cast<size_t>(y) * S + x])
        std::memcpy(&row[static_cast<size_t>(x) * 3], &ph.rgb[k * 3], 3);
    }
    for (int ci = 0; ci < nc; ++ci)
      for (int ch = 0; ch < 3; ++ch)
        inter[((y - by0) * nc + ci) * 3 + ch] = resampler_.horizontalAt(row.data(), 3, cols[ci], ch);
  }
  for (int orow : rows)
    for (int ci = 0; ci < nc; ++ci)
    {
      const int oc = cols[ci];
      for (int ch = 0; ch < 3; ++ch)
        out[(static_cast<size_t>(ch) * O + orow) * O + oc] = resampler_.verticalAt(orow, [&](int r) {
          return (r >= by0 && r < by1) ? inter[((r - by0) * nc + ci) * 3 + ch] : bg.horizontal[(static_cast<size_t>(r) * O + oc) * 3 + ch];
        });
    }
}

}  // namespace env
}  // namespace pldm
