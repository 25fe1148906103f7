#pragma once
/// @file render.h
/// PointMaze observation rendering without a GL context (docs/reference_implementation.md section 5.5): the reference camera's projection,
/// a PIL-exact bilinear resampler (crop 346 px -> 64 px), and the fast renderer that composites a MuJoCo-rendered
/// agent sprite onto a MuJoCo-rendered per-layout background. The assets themselves come from MuJoCo
/// (point_maze.h: buildMazeSprite / buildMazeBackground); this header needs neither MuJoCo nor OpenGL.
///
/// Images: high-resolution buffers are HWC RGB with row 0 at the top; observations are CHW uint8 (3 x 64 x 64).
/// Image right = world +x (layout row index i), image up = world +y (layout column j).

#include "pldm/common/config.h"
#include "pldm/common/params.h"

#include <nlohmann/json.hpp>

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace pldm
{
namespace env
{
/// The reference camera and image pipeline. Defaults are the reference's: gym's 500 x 500 offscreen frame of the free
/// camera (fovy 45, elevation -90, azimuth 90, lookat (3.5, 3.5, 0), distance = the model's extent), centre-cropped
/// to 346 px and resized to 64 px with PIL's bilinear filter. We render only the 346 px crop (the same frustum
/// with a narrower fovy), which is pixel-equivalent and half the GL work.
struct MazeCameraConfig
{
  MazeCameraConfig() { params().defaults(*this); }
  // Declared, with defaults, ranges and docs, in params().
  int full_size;
  int crop;
  int out;
  double fovy_deg;
  double lookat_x, lookat_y;
  double distance;
  int offsamples;
  int sprite_phases;

  static const Params<MazeCameraConfig>& params();

  /// Vertical field of view of the crop (same frustum as the centre of the full frame).
  double cropFovyDeg() const;
  /// Focal length in crop pixels.
  double focalPx() const;
  static MazeCameraConfig fromConfig(const ConfigNode& node);
  nlohmann::json toJson() const;
  static MazeCameraConfig fromJson(const nlohmann::json& j);
  void validate(const std::string& source = "maze camera") const;
};

/// Continuous crop-pixel coordinates (u = column, v = row from the top; pixel k spans [k, k + 1)) of the world
/// point (x, y, z) seen by the camera at height `distance` above the lookat point.
void projectToCrop(const MazeCameraConfig& cam, double distance, double x, double y, double z, double* u, double* v);

/// Separable resampler equal to PIL's `Image.resize(..., BILINEAR)` on 8-bit images (Pillow 9: triangle filter with
/// support scaled by the reduction factor, 22-bit fixed-point taps, horizontal pass then vertical pass, each rounded
/// to uint8). Needed exactly (not OpenCV's INTER_AREA / INTER_LINEAR) so that the fast renderer can recompute only
/// the output pixels the agent touches and still agree with a full-frame resize.
class PilBilinearResampler
{
public:
  PilBilinearResampler(int in_size, int out_size);
  int inSize() const { return in_; }
  int outSize() const { return out_; }
  /// Resizes an HWC image (in x in x channels) into CHW `out` (channels x out x out).
  void resize(const uint8_t* in_hwc, int channels, uint8_t* out_chw) const;
  /// Horizontal pass of one input row: `in_row` is in x channels (HWC), `out_row` out x channels.
  void horizontalRow(const uint8_t* in_row, int channels, uint8_t* out_row) const;
  /// One output sample of the horizontal pass (output column `oc`, channel `ch`) from an HWC row.
  uint8_t horizontalAt(const uint8_t* in_row, int channels, int oc, int ch) const;
  /// One output sample of the vertical pass: `column(r)` gives the intermediate value at input row r.
  template <typename F>
  uint8_t verticalAt(int orow, F&& column) const
  {
    int64_t acc = int64_t(1) << (kPrecisionBits - 1);
    const int lo = bounds_[2 * orow];
    const int n = bounds_[2 * orow + 1];
    for (int k = 0; k < n; ++k)
      acc += static_cast<int64_t>(column(lo + k)) * taps_[orow * ksize_ + k];
    return clip8(acc);
  }
  /// Input index range [first, first + count) feeding output index `o` (same for both axes).
  int first(int o) const { return bounds_[2 * o]; }
  int count(int o) const { return bounds_[2 * o + 1]; }

private:
  static constexpr int kPrecisionBits = 32 - 8 - 2;
  static uint8_t clip8(int64_t v)
  {
    v >>= kPrecisionBits;
    return static_cast<uint8_t>(v < 0 ? 0 : (v > 255 ? 255 : v));
  }
  int in_, out_, ksize_;
  std::vector<int> bounds_;  // per output: first input index, tap count
  std::vector<int32_t> taps_;
};

/// The agent as MuJoCo draws it: RGB, depth and coverage of the site sphere, pre-rendered at
/// sprite_phases x sprite_phases sub-pixel offsets. Layout-independent.
struct MazeSprite
{
  struct Phase
  {
    int left = 0, top = 0;  ///< position of the patch relative to floor(u), floor(v) of the agent centre
    int width = 0, height = 0;
    std::vector<uint8_t> rgb;    ///< height x width x 3
    std::vector<float> depth;    ///< height x width (GL window depth)
    std::vector<uint8_t> mask;   ///< 1 where the sphere covers the pixel
  };
  int phases = 4;
  double distance = 0.0;       ///< camera distance the sprite was rendered with
  std::vector<Phase> table;    ///< phases * phases entries, index pv * phases + pu
};

/// One layout's static scene (floor and walls, no agent) at crop resolution, plus its resampled passes.
struct MazeBackground
{
  std::string layout_key;
  int size = 0;                  ///< crop side
  std::vector<uint8_t> rgb;      ///< size x size x 3 (HWC, row 0 = top)
  std::vector<float> depth;      ///< size x size
  std::vector<uint8_t> horizontal;  ///< size x out x 3: the resampler's horizontal pass of rgb
  std::vector<uint8_t> frame;    ///< 3 x out x out: the background observation (CHW)
  /// Fills `horizontal` and `frame` from `rgb`.
  void finalize(const PilBilinearResampler& resampler);
};

/// Renders observations by compositing the sprite onto the background (depth-tested, so walls hide the part of the
/// agent under them) and recomputing only the output pixels whose filter support the sprite touches. Agrees with
/// MuJoCo's frame to the tolerance proven in test/maze (sub-pixel phase quantisation and MSAA edge blending).
class FastMazeRenderer
{
public:
  FastMazeRenderer(const MazeCameraConfig& cam, std::shared_ptr<const MazeSprite> sprite);
  /// Renders the agent at qpos (qx, qy) over `bg` into `out` (CHW, 3 x out x out).
  void render(const MazeBackground& bg, double qx, double qy, uint8_t* out) const;
  /// Composites the agent into a crop-resolution HWC copy of the background (used by tests and debugging).
  void compositeHiRes(const MazeBackground& bg, double qx, double qy, uint8_t* rgb_hwc) const;
  const MazeCameraConfig& camera() const { return cam_; }
  const PilBilinearResampler& resampler() const { return resampler_; }
  /// Camera distance the sprite was rendered with.
  double spriteDistance() const { return sprite_->distance; }

private:
  struct Placement
  {
    const MazeSprite::Phase* phase = nullptr;
    int x0 = 0, y0 = 0;  // crop pixel of the patch's top-left corner
  };
  Placement place(double qx, double qy) const;

  MazeCameraConfig cam_;
  std::shared_ptr<const MazeSprite> sprite_;
  PilBilinearResampler resampler_;
};

}  // namespace env
}  // namespace pldm
