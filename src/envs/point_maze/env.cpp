#include "pldm/envs/point_maze/env.h"

#include <GL/osmesa.h>
#include <dlfcn.h>
#include <fmt/format.h>
#include <mujoco/mujoco.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <mutex>

namespace pldm
{
namespace env
{
// ------------------------------------------------------------------------------------------------------------
const Params<PointMazePhysics>& PointMazePhysics::params()
{
  using P = PointMazePhysics;
  static const auto table =
      Params<P>()
          .add("timestep", &P::timestep, 0.01, 1e-5, 1.0,
               "s per physics step (Euler integrator, gravity 0, 20 solver iterations)")
          .add("damping", &P::damping, 1.0, 0.0, 1e4, "slide-joint damping")
          .add("gear", &P::gear, 100.0, 1e-6, 1e6, "motor gear")
          .add("agent_radius", &P::agent_radius, 0.1, 0.01, 0.49, "collision sphere (condim 1: frictionless contacts)")
          .add("max_velocity", &P::max_velocity, 5.0, 1e-6, 1e4, "|qvel_k| is clipped to this before every physics step")
          .add("action_repeat", &P::action_repeat, 4, 1, 1000,
               "physics steps per agent step (the reference's ActionRepeatWrapper)")
          .add("success_distance", &P::success_distance, 0.5, 1e-6, 10.0,
               "goal reached when ||qpos - goal|| < this after an agent step")
          .add("max_steps", &P::max_steps, 200, 1, 1000000, "agent steps per evaluation episode");
  return table;
}

PointMazePhysics PointMazePhysics::fromConfig(const ConfigNode& n)
{
  return params().make(n);
}

nlohmann::json PointMazePhysics::toJson() const { return params().toJson(*this); }

PointMazePhysics PointMazePhysics::fromJson(const nlohmann::json& j)
{
  return params().makeJson(j, "maze physics (json)");
}

std::string pointMazeMjcf(const MazeLayout& layout, const PointMazePhysics& ph, const MazeCameraConfig& cam,
                          bool d4rl_visuals)
{
  // The d4rl model (maze_model.py : point_maze), restated. <size> is ours: MuJoCo 2.2's automatic njmax / nconmax /
  // nstack made every mjData ~3.5 MB (13 ms of page faults each, seconds per 256-env batch); 2 dofs and at most a
  // few frictionless contacts need far less, and pointMazeStep throws if a limit is ever hit. The <visual><global>
  // line sizes the offscreen buffer for the crop and narrows the free camera's fovy to the crop's (same frustum as
  // the centre of the reference's 500 px frame).
  std::string x = fmt::format(
      R"(<mujoco model="point_maze">
  <compiler inertiafromgeom="true" angle="radian" coordinate="local"/>
  <option timestep="{ts}" gravity="0 0 0" iterations="20" integrator="Euler"/>
  <size nstack="50000" njmax="100" nconmax="20"/>
  <default>
    <joint damping="{damp}" limited="false"/>
    <geom friction=".5 .1 .1" density="1000" margin="0.002" condim="1" contype="2" conaffinity="1"/>
  </default>
  <asset>
    <texture type="2d" name="groundplane" builtin="checker" rgb1="0.2 0.3 0.4" rgb2="0.1 0.2 0.3" width="100" height="100"/>
{skybox}    <material name="groundplane" texture="groundplane" texrepeat="20 20"/>
    <material name="wall" rgba=".7 .5 .3 1"/>
    <material name="target" rgba=".6 .3 .3 1"/>
  </asset>
  <visual>
    <headlight ambient=".4 .4 .4" diffuse=".8 .8 .8" specular="0.1 0.1 0.1"/>
    <map znear=".01"/>
    <quality shadowsize="{shadow}" offsamples="{ms}"/>
    <global fovy="{fovy:.12g}" offwidth="{sz}" offheight="{sz}"/>
  </visual>
  <worldbody>
    <geom name="ground" size="40 40 0.25" pos="0 0 -0.1" type="plane" contype="1" conaffinity="0" material="groundplane"/>
    <body name="particle" pos="{off} {off} 0">
      <geom name="particle_geom" type="sphere" size="{rad}" rgba="0 0 0 0" contype="1"/>
      <site name="particle_site" pos="0 0 0" size="0.2" rgba="0.3 0.6 0.3 1"/>
      <joint name="ball_x" type="slide" pos="0 0 0" axis="1 0 0"/>
      <joint name="ball_y" type="slide" pos="0 0 0" axis="0 1 0"/>
    </body>
    <site name="target_site" pos="0 0 0" size="0.2" material="target"/>
)",
      fmt::arg("ts", ph.timestep), fmt::arg("damp", ph.damping), fmt::arg("ms", cam.offsamples),
      // d4rl asks for 2048 px shadow maps, but its only light (the headlight) casts no shadow: a 1 px map renders the
      // same frame and spares llvmpipe a 16 MB depth texture per context.
      fmt::arg("shadow", d4rl_visuals ? 2048 : 1),
      fmt::arg("fovy", cam.cropFovyDeg()), fmt::arg("sz", cam.crop), fmt::arg("off", kBodyOffset),
      fmt::arg("rad", ph.agent_radius),
      // d4rl's 800x800 gradient skybox is never visible from the top-down camera (the 80x80 ground plane fills the
      // view) but costs ~1 s to compile and upload; it is kept only on request.
      fmt::arg("skybox", d4rl_visuals ? "    <texture name=\"skybox\" type=\"skybox\" builtin=\"gradient\" rgb1=\".4 .6 .8\" "
                                       "rgb2=\"0 0 0\" width=\"800\" height=\"800\" mark=\"random\" markrgb=\"1 1 1\"/>\n"
                                     : ""));
  for (int i = 0; i < layout.rows(); ++i)
    for (int j = 0; j < layout.cols(); ++j)
      if (layout.isWall(i, j))
        x += fmt::format(
            "    <geom conaffinity=\"1\" type=\"box\" name=\"wall_{}_{}\" material=\"wall\" pos=\"{} {} 0\" "
            "size=\"0.5 0.5 0.2\"/>\n",
            i, j, i + 1, j + 1);
  x += fmt::format(R"(  </worldbody>
  <actuator>
    <motor joint="ball_x" ctrlrange="-1.0 1.0" ctrllimited="true" gear="{g}"/>
    <motor joint="ball_y" ctrlrange="-1.0 1.0" ctrllimited="true" gear="{g}"/>
  </actuator>
</mujoco>
)",
                   fmt::arg("g", ph.gear));
  return x;
}

void checkMujocoVersion()
{
  if (mj_version() != mjVERSION_HEADER)
    throw RenderError(fmt::format("MuJoCo library version {} does not match the headers pldm was built with ({}); "
                                  "install libmujoco2.2.2 / libmujoco-dev 2.2.2 (scripts/install_deps.sh)",
                                  mj_version(), mjVERSION_HEADER));
}

// ------------------------------------------------------------------------------------------------------------
PointMazeModel::PointMazeModel(const MazeLayout& layout, const PointMazePhysics& physics, const MazeCameraConfig& cam,
                               bool d4rl_visuals)
  : layout_(layout), physics_(physics), cam_(cam)
{
  checkMujocoVersion();
  cam_.validate();
  const std::string xml = pointMazeMjcf(layout, physics, cam, d4rl_visuals);
  mjVFS vfs;
  mj_defaultVFS(&vfs);
  const char* name = "point_maze.xml";
  if (mj_makeEmptyFileVFS(&vfs, name, static_cast<int>(xml.size())) != 0)
    throw std::runtime_error("PointMazeModel: MuJoCo VFS is full");
  std::memcpy(vfs.filedata[mj_findFileVFS(&vfs, name)], xml.data(), xml.size());
  char err[1024] = {0};
  m_ = mj_loadXML(name, &vfs, err, sizeof(err));
  mj_deleteVFS(&vfs);
  if (!m_)
    throw std::runtime_error(fmt::format("PointMazeModel: MuJoCo rejected the MJCF of layout '{}': {}", layout.compact(), err));
}

PointMazeModel::~PointMazeModel()
{
  if (m_)
    mj_deleteModel(m_);
}

double PointMazeModel::cameraDistance() const
{
  return cam_.distance > 0.0 ? cam_.distance : m_->stat.extent;
}

void pointMazeStep(const PointMazeModel& model, mjData* d, const double action[2])
{
  const mjModel* m = model.model();
  const double vmax = model.physics().max_velocity;
  for (int r = 0; r < model.physics().action_repeat; ++r)
  {
    // d4rl MazeEnv.step: clip the velocity, then one physics step with the (already bounded) control.
    for (int k = 0; k < 2; ++k)
      d->qvel[k] = std::clamp(d->qvel[k], -vmax, vmax);
    d->ctrl[0] = action[0];
    d->ctrl[1] = action[1];
    mj_step(m, d);
  }
  // Dropped contacts or constraints would be silently wrong physics: fail loudly instead.
  if (d->warning[mjWARN_CONTACTFULL].number > 0 || d->warning[mjWARN_CNSTRFULL].number > 0 ||
      d->warning[mjWARN_BADQACC].number > 0)
    throw std::runtime_error(fmt::format("point maze physics: MuJoCo warning (contact full {}, constraint full {}, bad "
                                         "qacc {}) on layout '{}'",
                                         d->warning[mjWARN_CONTACTFULL].number, d->warning[mjWARN_CNSTRFULL].number,
                                         d->warning[mjWARN_BADQACC].number, model.layout().compact()));
}

// ------------------------------------------------------------------------------------------------------------
namespace
{
/// libOSMesa entry points, resolved once with dlopen (MuJoCo's own GL loader also dlopens the unversioned name).
struct OsMesaApi
{
  using CreateFn = OSMesaContext (*)(GLenum, GLint, GLint, GLint, OSMesaContext);
  using MakeCurrentFn = GLboolean (*)(OSMesaContext, void*, GLenum, GLsizei, GLsizei);
  using DestroyFn = void (*)(OSMesaContext);
  CreateFn create = nullptr;
  MakeCurrentFn make_current = nullptr;
  DestroyFn destroy = nullptr;
};

const OsMesaApi& osmesa()
{
  static std::mutex mu;
  static OsMesaApi api;
  static std::string error;
  std::lock_guard<std::mutex> lock(mu);
  if (api.create)
    return api;
  const char* override_name = std::getenv("PLDM_OSMESA_LIBRARY");
  std::vector<std::string> names;
  if (override_name && *override_name)
    names.push_back(override_name);
  else
    names = {"libOSMesa.so", "libOSMesa.so.8"};
  void* lib = nullptr;
  std::string tried;
  for (const auto& n : names)
  {
    lib = ::dlopen(n.c_str(), RTLD_NOW | RTLD_GLOBAL);
    if (lib)
      break;
    const char* e = ::dlerror();
    tried += fmt::format("\n  {}: {}", n, e ? e : "not found");
  }
  if (!lib)
    throw RenderError(fmt::format("cannot load the OSMesa library for headless MuJoCo rendering (install "
                                  "libosmesa6-dev: scripts/install_deps.sh):{}",
                                  tried));
  api.create = reinterpret_cast<OsMesaApi::CreateFn>(::dlsym(lib, "OSMesaCreateContextExt"));
  api.make_current = reinterpret_cast<OsMesaApi::MakeCurrentFn>(::dlsym(lib, "OSMesaMakeCurrent"));
  api.destroy = reinterpret_cast<OsMesaApi::DestroyFn>(::dlsym(lib, "OSMesaDestroyContext"));
  if (!api.create || !api.make_current || !api.destroy)
  {
    api = OsMesaApi{};
    throw RenderError("the loaded OSMesa library lacks OSMesaCreateContextExt / OSMesaMakeCurrent / "
                      "OSMesaDestroyContext");
  }
  return api;
}
}  // namespace

struct MujocoMazeRenderer::Impl
{
  std::shared_ptr<const PointMazeModel> model;
  mjData* d = nullptr;
  OSMesaContext ctx = nullptr;
  std::vector<unsigned char> window;
  mjvScene scn;
  mjvCamera cam;
  mjvOption opt;
  mjrContext con;
  bool gl_ready = false;
  std::vector<unsigned char> rgb_up;  // bottom-up rows as GL returns them
  std::vector<float> depth_up;
  PilBilinearResampler resampler;
  std::vector<unsigned char> crop;

  explicit Impl(std::shared_ptr<const PointMazeModel> m)
    : model(std::move(m)), resampler(model->camera().crop, model->camera().out)
  {
    const auto& api = osmesa();
    // Rasterise in the calling thread: faster for small frames and free of thread hand-off jitter.
    ::setenv("LP_NUM_THREADS", "0", /*overwrite=*/0);
    const int S = model->camera().crop;
    ctx = api.create(OSMESA_RGBA, 24, 8, 8, nullptr);
    if (!ctx)
      throw RenderError("OSMesaCreateContextExt failed (no software GL context)");
    window.assign(static_cast<size_t>(S) * S * 4, 0);
    if (!api.make_current(ctx, window.data(), GL_UNSIGNED_BYTE, S, S))
      throw RenderError("OSMesaMakeCurrent failed");
    const mjModel* mm = model->model();
    d = mj_makeData(mm);
    mjv_defaultScene(&scn);
    mjv_defaultCamera(&cam);
    mjv_defaultOption(&opt);
    mjr_defaultContext(&con);
    mjv_makeScene(mm, &scn, 100);
    mjr_makeContext(mm, &con, mjFONTSCALE_100);
    gl_ready = true;
    mjr_setBuffer(mjFB_OFFSCREEN, &con);
    if (con.currentBuffer != mjFB_OFFSCREEN)
      throw RenderError("MuJoCo could not select its offscreen framebuffer in the OSMesa context");
    // The reference's view: free camera straight down at the grid centre, mujoco_py's distance (model extent).
    cam.type = mjCAMERA_FREE;
    cam.lookat[0] = model->camera().lookat_x;
    cam.lookat[1] = model->camera().lookat_y;
    cam.lookat[2] = 0.0;
    cam.distance = model->cameraDistance();
    cam.azimuth = 90.0;
    cam.elevation = -90.0;
    rgb_up.resize(static_cast<size_t>(S) * S * 3);
    depth_up.resize(static_cast<size_t>(S) * S);
    crop.resize(static_cast<size_t>(S) * S * 3);
  }

  ~Impl()
  {
    if (ctx)
      osmesa().make_current(ctx, window.data(), GL_UNSIGNED_BYTE, model->camera().crop, model->camera().crop);
    if (gl_ready)
    {
      mjr_freeContext(&con);
      mjv_freeScene(&scn);
    }
    if (d)
      mj_deleteData(d);
    if (ctx)
      osmesa().destroy(ctx);
  }
};

MujocoMazeRenderer::MujocoMazeRenderer(std::shared_ptr<const PointMazeModel> model)
  : impl_(std::make_unique<Impl>(std::move(model)))
{
}

MujocoMazeRenderer::~MujocoMazeRenderer() = default;

void MujocoMazeRenderer::renderCrop(double qx, double qy, uint8_t* rgb, float* depth)
{
  renderWindow(qx, qy, 0, 0, impl_->model->camera().crop, rgb, depth);
}

void MujocoMazeRenderer::renderWindow(double qx, double qy, int x0, int y0, int size, uint8_t* rgb, float* depth)
{
  auto& I = *impl_;
  const int S = I.model->camera().crop;
  if (size < 1 || x0 < 0 || y0 < 0 || x0 + size > S || y0 + size > S)
    throw std::invalid_argument(fmt::format("MujocoMazeRenderer: window ({}, {}) + {} outside the {} px crop", x0, y0,
                                            size, S));
  if (!std::isfinite(qx) || !std::isfinite(qy))
    throw std::invalid_argument(fmt::format("MujocoMazeRenderer: non-finite agent position ({}, {})", qx, qy));
  if (!osmesa().make_current(I.ctx, I.window.data(), GL_UNSIGNED_BYTE, S, S))
    throw RenderError("OSMesaMakeCurrent failed");
  const mjModel* m = I.model->model();
  I.d->qpos[0] = qx;
  I.d->qpos[1] = qy;
  I.d->qvel[0] = I.d->qvel[1] = 0.0;
  mj_forward(m, I.d);
  mjv_updateScene(m, I.d, &I.opt, nullptr, &I.cam, mjCAT_ALL, &I.scn);
  if (size != S)
  {
    // Slice the symmetric crop frustum down to the window (square, so MuJoCo's aspect-derived left/right match).
    for (auto& c : I.scn.camera)
    {
      const float top = c.frustum_top, px = 2.0f * top / S;
      const float left = c.frustum_center - top + x0 * px;
      c.frustum_top = top - y0 * px;
      c.frustum_bottom = c.frustum_top - size * px;
      c.frustum_center = left + 0.5f * size * px;
    }
  }
  const mjrRect vp = {0, 0, size, size};
  mjr_render(vp, &I.scn, &I.con);
  mjr_readPixels(I.rgb_up.data(), depth ? I.depth_up.data() : nullptr, vp, &I.con);
  // GL rows run bottom-up; observations are top-down.
  for (int r = 0; r < size; ++r)
  {
    std::memcpy(rgb + static_cast<size_t>(r) * size * 3, &I.rgb_up[static_cast<size_t>(size - 1 - r) * size * 3],
                size * 3);
    if (depth)
      std::memcpy(depth + static_cast<size_t>(r) * size, &I.depth_up[static_cast<size_t>(size - 1 - r) * size],
                  size * sizeof(float));
  }
}

void MujocoMazeRenderer::render(double qx, double qy, uint8_t* out)
{
  renderCrop(qx, qy, impl_->crop.data(), nullptr);
  impl_->resampler.resize(impl_->crop.data(), 3, out);
}

// ------------------------------------------------------------------------------------------------------------
std::shared_ptr<const MazeSprite> buildMazeSprite(const MazeCameraConfig& cam, const PointMazePhysics& physics)
{
  static std::mutex mu;
  static std::map<std::string, std::shared_ptr<const MazeSprite>> cache;
  const std::string key = cam.toJson().dump() + physics.toJson().dump();
  std::lock_guard<std::mutex> lock(mu);
  if (auto it = cache.find(key); it != cache.end())
    return it->second;

  // An open layout puts nothing but floor around the view centre, where the sprite is rendered.
  auto model = std::make_shared<PointMazeModel>(MazeLayout::parse("OOOO/OOOO/OOOO/OOOO"), physics, cam);
  MujocoMazeRenderer r(model);
  const int S = cam.crop;
  const double dist = model->cameraDistance();
  const double f = cam.focalPx();
  // Window around the view centre, wide enough for the 0.2-radius site sphere at any phase.
  const int W = std::min(S, 2 * static_cast<int>(std::ceil(0.2 * f / (dist - 0.2))) + 8);
  const int wx0 = S / 2 - W / 2;
  std::vector<uint8_t> rgb(static_cast<size_t>(W) * W * 3), bg_rgb(rgb.size());
  std::vector<float> depth(static_cast<size_t>(W) * W), bg_depth(depth.size());
  r.renderWindow(MujocoMazeRenderer::kHiddenQpos, MujocoMazeRenderer::kHiddenQpos, wx0, wx0, W, bg_rgb.data(),
                 bg_depth.data());

  auto sprite = std::make_shared<MazeSprite>();
  sprite->phases = cam.sprite_phases;
  sprite->distance = dist;
  const int P = cam.sprite_phases;
  for (int pv = 0; pv < P; ++pv)
    for (int pu = 0; pu < P; ++pu)
    {
      // Agent centre at crop pixel (S/2 + (pu + 0.5)/P, S/2 + (pv + 0.5)/P): the middle of each phase bin.
      const double u = std::floor(0.5 * S) + (pu + 0.5) / P, v = std::floor(0.5 * S) + (pv + 0.5) / P;
      const double wx = cam.lookat_x + (u - 0.5 * S) * dist / f;
      const double wy = cam.lookat_y - (v - 0.5 * S) * dist / f;
      r.renderWindow(wx - kBodyOffset, wy - kBodyOffset, wx0, wx0, W, rgb.data(), depth.data());
      int x0 = W, y0 = W, x1 = -1, y1 = -1;
      for (int y = 0; y < W; ++y)
        for (int x = 0; x < W; ++x)
          if (depth[y * W + x] < bg_depth[y * W + x] - 1e-7f)
          {
            x0 = std::min(x0, x), x1 = std::max(x1, x), y0 = std::min(y0, y), y1 = std::max(y1, y);
          }
      if (x1 < 0)
        throw RenderError("buildMazeSprite: the agent did not appear in MuJoCo's frame (camera misconfigured?)");
      if (x0 == 0 || y0 == 0 || x1 == W - 1 || y1 == W - 1)
        throw RenderError("buildMazeSprite: the agent sprite touches the render window's edge");
      MazeSprite::Phase ph;
      ph.left = wx0 + x0 - static_cast<int>(std::floor(u));
      ph.top = wx0 + y0 - static_cast<int>(std::floor(v));
      ph.width = x1 - x0 + 1;
      ph.height = y1 - y0 + 1;
      for (int y = y0; y <= y1; ++y)
        for (int x = x0; x <= x1; ++x)
        {
          const size_t k = static_cast<size_t>(y) * W + x;
          ph.mask.push_back(depth[k] < bg_depth[k] - 1e-7f ? 1 : 0);
          ph.depth.push_back(depth[k]);
          ph.rgb.insert(ph.rgb.end(), &rgb[k * 3], &rgb[k * 3] + 3);
        }
      sprite->table.push_back(std::move(ph));
    }
  cache[key] = sprite;
  return sprite;
}

std::shared_ptr<const MazeBackground> buildMazeBackground(const PointMazeModel& model)
{
  // A renderer of its own (not shared): the model is owned by the caller.
  auto shared = std::shared_ptr<const PointMazeModel>(&model, [](const PointMazeModel*) {});
  MujocoMazeRenderer r(shared);
  const int S = model.camera().crop;
  auto bg = std::make_shared<MazeBackground>();
  bg->layout_key = model.layout().key();
  bg->size = S;
  bg->rgb.resize(static_cast<size_t>(S) * S * 3);
  bg->depth.resize(static_cast<size_t>(S) * S);
  r.renderCrop(MujocoMazeRenderer::kHiddenQpos, MujocoMazeRenderer::kHiddenQpos, bg->rgb.data(), bg->depth.data());
  bg->finalize(PilBilinearResampler(S, model.camera().out));
  return bg;
}

MazeRenderBackend renderBackendFromString(const std::string& s)
{
  if (s == "fast")
    return MazeRenderBackend::kFast;
  if (s == "mujoco")
    return MazeRenderBackend::kMujoco;
  throw std::invalid_argument(fmt::format("unknown maze render backend '{}' (fast | mujoco)", s));
}

std::string toString(MazeRenderBackend b)
{
  return b == MazeRenderBackend::kFast ? "fast" : "mujoco";
}

// ------------------------------------------------------------------------------------------------------------
struct PointMazeEnv::Slot
{
  std::shared_ptr<PointMazeModel> model;
  std::unique_ptr<MujocoMazeRenderer> mujoco;   // lazily, backend kMujoco
  std::shared_ptr<const MazeBackground> background;  // lazily, backend kFast
};

PointMazeEnv::PointMazeEnv(const std::vector<MazeLayout>& layouts, int num_envs, uint64_t seed,
                           const PointMazePhysics& physics, const MazeCameraConfig& cam, MazeRenderBackend backend)
  : num_envs_(num_envs), physics_(physics), cam_(cam), backend_(backend), rng_(seed)
{
  if (num_envs < 1)
    throw std::invalid_argument(fmt::format("PointMazeEnv: num_envs = {} must be >= 1", num_envs));
  if (layouts.size() != 1 && static_cast<int>(layouts.size()) != num_envs)
    throw std::invalid_argument(fmt::format("PointMazeEnv: {} layouts for {} environments (give 1 or {})",
                                            layouts.size(), num_envs, num_envs));
  cam_.validate();
  states_ = BatchMatrix::Zero(num_envs, 4);
  for (int k = 0; k < num_envs; ++k)
  {
    Slot& s = slot(layouts.size() == 1 ? layouts[0] : layouts[k]);
    env_slot_.push_back(&s);
    data_.push_back(mj_makeData(s.model->model()));
  }
  syncStates();
}

PointMazeEnv::~PointMazeEnv()
{
  for (auto* d : data_)
    mj_deleteData(d);
}

PointMazeEnv::Slot& PointMazeEnv::slot(const MazeLayout& layout) const
{
  auto& s = slots_[layout.key()];
  if (!s)
  {
    s = std::make_unique<Slot>();
    s->model = std::make_shared<PointMazeModel>(layout, physics_, cam_);
  }
  return *s;
}

void PointMazeEnv::syncStates()
{
  for (int k = 0; k < num_envs_; ++k)
  {
    states_(k, 0) = data_[k]->qpos[0];
    states_(k, 1) = data_[k]->qpos[1];
    states_(k, 2) = data_[k]->qvel[0];
    states_(k, 3) = data_[k]->qvel[1];
  }
}

void PointMazeEnv::reset(const BatchMatrix& states)
{
  if (states.rows() != num_envs_ || states.cols() != 4)
    throw std::invalid_argument(fmt::format("PointMazeEnv::reset: states are {}x{}, expected {}x4", states.rows(),
                                            states.cols(), num_envs_));
  if (!states.allFinite())
    throw std::invalid_argument("PointMazeEnv::reset: non-finite state");
  for (int k = 0; k < num_envs_; ++k)
  {
    mjData* d = data_[k];
    const mjModel* m = env_slot_[k]->model->model();
    mj_resetData(m, d);
    d->qpos[0] = states(k, 0);
    d->qpos[1] = states(k, 1);
    d->qvel[0] = states(k, 2);
    d->qvel[1] = states(k, 3);
    mj_forward(m, d);
  }
  syncStates();
}

void PointMazeEnv::step(const BatchMatrix& actions)
{
  if (actions.rows() != num_envs_ || actions.cols() != 2)
    throw std::invalid_argument(fmt::format("PointMazeEnv::step: actions are {}x{}, expected {}x2", actions.rows(),
                                            actions.cols(), num_envs_));
  // Validate the whole batch first, so that a bad action never leaves the batch half-stepped.
  for (int k = 0; k < num_envs_; ++k)
    for (int c = 0; c < 2; ++c)
    {
      const double a = actions(k, c);
      if (!std::isfinite(a) || a < -1.0 || a > 1.0)
        throw std::invalid_argument(fmt::format("PointMazeEnv::step: action[{}][{}] = {} is outside the control "
                                                "range [-1, 1]",
                                                k, c, a));
    }
  for (int k = 0; k < num_envs_; ++k)
  {
    const double a[2] = {actions(k, 0), actions(k, 1)};
    pointMazeStep(*env_slot_[k]->model, data_[k], a);
  }
  syncStates();
}

BatchMatrix PointMazeEnv::sampleStarts(double jitter)
{
  BatchMatrix s = BatchMatrix::Zero(num_envs_, 4);
  for (int k = 0; k < num_envs_; ++k)
  {
    const auto open = env_slot_[k]->model->layout().openCells();
    const Cell c = open[rng_.uniformInt(0, static_cast<int64_t>(open.size()) - 1)];
    s(k, 0) = c.i + rng_.uniform(-jitter, jitter);
    s(k, 1) = c.j + rng_.uniform(-jitter, jitter);
  }
  return s;
}

void PointMazeEnv::setLayout(int k, const MazeLayout& layout)
{
  if (k < 0 || k >= num_envs_)
    throw std::out_of_range(fmt::format("PointMazeEnv::setLayout: env {} of {}", k, num_envs_));
  Slot& s = slot(layout);
  mj_deleteData(data_[k]);
  env_slot_[k] = &s;
  data_[k] = mj_makeData(s.model->model());
  const BatchMatrix keep = states_;
  data_[k]->qpos[0] = keep(k, 0);
  data_[k]->qpos[1] = keep(k, 1);
  mj_forward(s.model->model(), data_[k]);
  syncStates();
}

const MazeLayout& PointMazeEnv::layout(int k) const
{
  return env_slot_.at(k)->model->layout();
}

std::vector<bool> PointMazeEnv::goalReached(const BatchMatrix& goals) const
{
  if (goals.rows() != num_envs_ || goals.cols() != 2)
    throw std::invalid_argument(fmt::format("PointMazeEnv::goalReached: goals are {}x{}, expected {}x2", goals.rows(),
                                            goals.cols(), num_envs_));
  std::vector<bool> out(num_envs_);
  for (int k = 0; k < num_envs_; ++k)
    out[k] = std::hypot(states_(k, 0) - goals(k, 0), states_(k, 1) - goals(k, 1)) < physics_.success_distance;
  return out;
}

void PointMazeEnv::renderAt(int k, double qx, double qy, uint8_t* out) const
{
  Slot& s = *env_slot_.at(k);
  if (backend_ == MazeRenderBackend::kMujoco)
  {
    if (!s.mujoco)
      s.mujoco = std::make_unique<MujocoMazeRenderer>(s.model);
    s.mujoco->render(qx, qy, out);
    return;
  }
  if (!fast_)
    fast_ = std::make_unique<FastMazeRenderer>(cam_, buildMazeSprite(cam_, physics_));
  if (!s.background)
  {
    // The sprite and every background must share one camera distance (mujoco_py's model extent).
    const double sd = fast_->spriteDistance();
    if (std::abs(s.model->cameraDistance() - sd) > 1e-9)
      throw RenderError(fmt::format("layout '{}' has camera distance {} but the sprite was rendered at {}; set "
                                    "render.distance explicitly",
                                    s.model->layout().compact(), s.model->cameraDistance(), sd));
    s.background = buildMazeBackground(*s.model);
  }
  fast_->render(*s.background, qx, qy, out);
}

void PointMazeEnv::render(uint8_t* out) const
{
  const int64_t n = observationSpec().size();
  for (int k = 0; k < num_envs_; ++k)
    renderAt(k, states_(k, 0), states_(k, 1), out + k * n);
}

}  // namespace env
}  // namespace pldm
