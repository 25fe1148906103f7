// The PointMaze env on MuJoCo: MJCF from a layout, the physics against hand-computed cases, batched stepping,
// bad input, and the OSMesa render (image statistics, fast renderer vs MuJoCo, PIL-exact resize).

#include "pldm/envs/point_maze/env.h"
#include "test_util.h"

#include <gtest/gtest.h>
#include <mujoco/mujoco.h>

#include <cmath>
#include <regex>

namespace pldm
{
namespace env
{
namespace
{
const char* kMap0 = "####/#OOO/OO#O/#O#O";  // training map 0: ##OOO# / #OO#O# / ##O#O# between wall rows

BatchMatrix state(double x, double y, double vx = 0, double vy = 0)
{
  BatchMatrix s(1, 4);
  s << x, y, vx, vy;
  return s;
}

BatchMatrix action(double ax, double ay)
{
  BatchMatrix a(1, 2);
  a << ax, ay;
  return a;
}

/// One MuJoCo Euler sub-step of a damped point mass, by hand: MuJoCo's Euler integrates joint damping implicitly,
/// (m + h b) v' = m v + h f, then x' = x + h v'.
void handStep(double& x, double& v, double f, double m, double h = 0.01, double b = 1.0)
{
  v = std::clamp(v, -5.0, 5.0);
  v = (m * v + h * f) / (m + h * b);
  x += h * v;
}

const double kMass = 1000.0 * 4.0 / 3.0 * M_PI * 0.001;  // sphere radius 0.1, density 1000
}  // namespace

TEST(PointMaze, MjcfFollowsTheLayoutAndD4rlPhysics)
{
  const auto layout = MazeLayout::parse(kMap0);
  const std::string xml = pointMazeMjcf(layout);
  // One wall box per '#', centred at (i + 1, j + 1).
  const std::regex wall(R"re(name="wall_(\d+)_(\d+)" material="wall" pos="(\d+) (\d+) 0")re");
  int walls = 0;
  for (auto it = std::sregex_iterator(xml.begin(), xml.end(), wall); it != std::sregex_iterator(); ++it, ++walls)
  {
    const int i = std::stoi((*it)[1]), j = std::stoi((*it)[2]);
    EXPECT_TRUE(layout.isWall(i, j));
    EXPECT_EQ(std::stoi((*it)[3]), i + 1);
    EXPECT_EQ(std::stoi((*it)[4]), j + 1);
  }
  EXPECT_EQ(walls, 36 - layout.numOpen());
  EXPECT_NE(xml.find(R"(integrator="Euler")"), std::string::npos);
  EXPECT_NE(xml.find(R"re(<body name="particle" pos="1.2 1.2 0">)re"), std::string::npos);

  PointMazeModel model(layout, PointMazePhysics{}, MazeCameraConfig{});
  const mjModel* m = model.model();
  EXPECT_EQ(m->ngeom, walls + 2);  // + ground + agent sphere
  EXPECT_EQ(m->nq, 2);
  EXPECT_EQ(m->nu, 2);
  EXPECT_DOUBLE_EQ(m->opt.timestep, 0.01);
  EXPECT_EQ(m->opt.integrator, mjINT_EULER);
  EXPECT_EQ(m->opt.gravity[2], 0.0);
  EXPECT_DOUBLE_EQ(m->dof_damping[0], 1.0);
  EXPECT_DOUBLE_EQ(m->actuator_gear[0], 100.0);
  EXPECT_DOUBLE_EQ(m->actuator_ctrlrange[1], 1.0);
  for (int g = 0; g < m->ngeom; ++g)
    EXPECT_EQ(m->geom_condim[g], 1);
  EXPECT_NEAR(m->body_mass[1], kMass, 1e-9);
  EXPECT_NEAR(m->geom_size[3 * mj_name2id(m, mjOBJ_GEOM, "particle_geom")], 0.1, 1e-12);
}

TEST(PointMaze, FreeFlightMatchesHandComputedEulerWithVelocityClip)
{
  // Open 4x4 interior: the agent at the centre never touches a wall in one step.
  PointMazeEnv env({MazeLayout::parse("OOOO/OOOO/OOOO/OOOO")}, 1, 0);
  // Coasting from an over-limit velocity: clipped to 5 before the first sub-step, then damped.
  env.reset(state(2.3, 2.3, 8.0, -7.0));
  env.step(action(0.0, 0.0));
  double x = 2.3, vx = 8.0, y = 2.3, vy = -7.0;
  for (int k = 0; k < 4; ++k)
  {
    handStep(x, vx, 0.0, kMass);
    handStep(y, vy, 0.0, kMass);
  }
  EXPECT_NEAR(env.states()(0, 0), x, 1e-12);
  EXPECT_NEAR(env.states()(0, 1), y, 1e-12);
  EXPECT_NEAR(env.states()(0, 2), vx, 1e-12);
  EXPECT_NEAR(env.states()(0, 3), vy, 1e-12);
  EXPECT_LT(env.states()(0, 2), 5.0);  // the 8.0 was clipped

  // Full thrust from 4.9: the first sub-step exceeds 5, the clip before the second pulls it back.
  env.reset(state(2.3, 2.3, 4.9, 0.0));
  env.step(action(1.0, -0.5));
  x = 2.3, vx = 4.9, y = 2.3, vy = 0.0;
  for (int k = 0; k < 4; ++k)
  {
    handStep(x, vx, 100.0, kMass);
    handStep(y, vy, -50.0, kMass);
  }
  EXPECT_NEAR(env.states()(0, 0), x, 1e-12);
  EXPECT_NEAR(env.states()(0, 1), y, 1e-12);
  EXPECT_NEAR(env.states()(0, 2), vx, 1e-12);
  EXPECT_GT(vx, 5.0);  // the last sub-step's velocity is not clipped until the next step (as in d4rl)
}

TEST(PointMaze, AWallStopsTheAgent)
{
  // Map 0, cell (2, 4): the border wall cell (2, 5) has its face at world y = 5.5, i.e. qpos y = 4.3; the agent's
  // collision radius is 0.1, so it must stop near qpos y = 4.2 (the reference measured a maximum of 4.2485).
  PointMazeEnv env({MazeLayout::parse(kMap0)}, 1, 0);
  env.reset(state(2.0, 4.0));
  double max_y = 0.0;
  for (int t = 0; t < 60; ++t)
  {
    env.step(action(0.0, 1.0));
    max_y = std::max(max_y, env.states()(0, 1));
  }
  EXPECT_LT(max_y, 4.3);
  EXPECT_GT(env.states()(0, 1), 4.15);
  EXPECT_LT(std::abs(env.states()(0, 3)), 0.05);   // at rest against the wall
  EXPECT_NEAR(env.states()(0, 0), 2.0, 1e-9);      // frictionless: no sideways force
  // Without the wall the same thrust flies far beyond it (so the check above can fail).
  PointMazeEnv open({MazeLayout::parse("OOOO/OOOO/OOOO/OOOO")}, 1, 0);
  open.reset(state(2.0, 1.0));
  for (int t = 0; t < 10; ++t)
    open.step(action(0.0, 1.0));
  EXPECT_GT(open.states()(0, 1) - 1.0, 1.5);
}

TEST(PointMaze, BatchedStepsAreIndependentAndReproducible)
{
  const std::vector<MazeLayout> layouts = {MazeLayout::parse(kMap0), MazeLayout::parse("OO##/#OOO/OOOO/OO##"),
                                           MazeLayout::parse(kMap0)};
  PointMazeEnv a(layouts, 3, 5), b(layouts, 3, 5);
  const BatchMatrix s = a.sampleStarts();
  EXPECT_EQ(s, b.sampleStarts());  // seeded
  for (int k = 0; k < 3; ++k)
  {
    const Cell c{static_cast<int>(std::lround(s(k, 0))), static_cast<int>(std::lround(s(k, 1)))};
    EXPECT_TRUE(layouts[k].isOpen(c.i, c.j));
    EXPECT_LE(std::abs(s(k, 0) - c.i), 0.1);
  }
  a.reset(s);
  b.reset(s);
  Rng rng(3);
  for (int t = 0; t < 30; ++t)
  {
    BatchMatrix act(3, 2);
    for (int k = 0; k < 3; ++k)
      act.row(k) << rng.uniform(-1, 1), rng.uniform(-1, 1);
    a.step(act);
    b.step(act);
  }
  EXPECT_EQ(a.states(), b.states());
  // Env 0 and env 2 share a layout and start apart: stepping env 2 alone gives the same trajectory.
  PointMazeEnv single({layouts[2]}, 1, 0);
  single.reset(s.row(2));
  Rng rng2(3);
  for (int t = 0; t < 30; ++t)
  {
    double u[6];
    for (double& v : u)
      v = rng2.uniform(-1, 1);
    single.step(action(u[4], u[5]));
  }
  EXPECT_EQ(single.states().row(0), a.states().row(2));
  BatchMatrix goals = a.states().leftCols(2);
  goals(1, 0) += 0.6;
  const auto reached = a.goalReached(goals);
  EXPECT_TRUE(reached[0]);
  EXPECT_FALSE(reached[1]);
}

TEST(PointMaze, BadInputIsRejectedWithoutSideEffects)
{
  PointMazeEnv env({MazeLayout::parse(kMap0)}, 2, 0);
  BatchMatrix s(2, 4);
  s << 2.0, 2.0, 0, 0, 3.0, 4.0, 0, 0;
  env.reset(s);
  BatchMatrix bad(2, 2);
  bad << 0.5, 0.5, 1.5, 0.0;
  try
  {
    env.step(bad);
    FAIL() << "expected an error";
  }
  catch (const std::invalid_argument& e)
  {
    EXPECT_NE(std::string(e.what()).find("action[1][0] = 1.5 is outside the control range [-1, 1]"), std::string::npos);
  }
  EXPECT_EQ(env.states(), (BatchMatrix(2, 4) << 2.0, 2.0, 0, 0, 3.0, 4.0, 0, 0).finished());  // nothing stepped
  bad << 0.5, std::nan(""), 0, 0;
  EXPECT_THROW(env.step(bad), std::invalid_argument);
  EXPECT_THROW(env.step(BatchMatrix::Zero(1, 2)), std::invalid_argument);
  s(0, 2) = INFINITY;
  EXPECT_THROW(env.reset(s), std::invalid_argument);
  EXPECT_THROW(PointMazeEnv({MazeLayout::parse(kMap0), MazeLayout::parse(kMap0)}, 3, 0), std::invalid_argument);
  EXPECT_THROW(renderBackendFromString("opengl"), std::invalid_argument);
}

TEST(PointMazeRender, PilBilinearResamplerMatchesPillow)
{
  // Pillow 9.4: Image.fromarray(a).resize((6, 6), Image.BILINEAR) for the pattern below (CHW values).
  const int expected[] = {
      71,  161, 94,  155, 95,  152, 105, 159, 102, 160, 95,  172, 139, 129, 121, 142, 114, 158, 165, 102, 148, 105,
      144, 118, 167, 98,  161, 93,  156, 87,  144, 107, 156, 103, 157, 88,  15,  33,  74,  138, 157, 75,  70,  88,
      129, 169, 121, 121, 160, 143, 128, 116, 130, 132, 139, 114, 125, 136, 128, 132, 119, 107, 131, 125, 127, 125,
      116, 134, 124, 134, 131, 118, 62,  140, 87,  123, 110, 103, 137, 93,  123, 102, 110, 114, 100, 116, 105, 113,
      110, 108, 100, 116, 105, 113, 110, 108, 137, 93,  123, 102, 110, 114, 62,  140, 87,  123, 110, 103};
  std::vector<uint8_t> in(20 * 20 * 3), out(3 * 36);
  for (int y = 0; y < 20; ++y)
    for (int x = 0; x < 20; ++x)
    {
      in[(y * 20 + x) * 3 + 0] = static_cast<uint8_t>((x * 37 + y * 11) % 256);
      in[(y * 20 + x) * 3 + 1] = static_cast<uint8_t>((x * x + 3 * y * y) % 256);
      in[(y * 20 + x) * 3 + 2] = ((x / 3 + y / 4) % 2) ? 200 : 20;
    }
  PilBilinearResampler(20, 6).resize(in.data(), 3, out.data());
  for (int k = 0; k < 3 * 36; ++k)
    ASSERT_EQ(out[k], expected[k]) << "at " << k;
}

namespace
{
struct Rgb
{
  double r = 0, g = 0, b = 0;
};
/// Mean colour of the 4x4 px block at the centre of cell (i, j) in a 64 px CHW frame: the 6x6 grid fills the crop,
/// image column ~ i, image row ~ 5 - j (image up = world +y).
Rgb cellColour(const std::vector<uint8_t>& f, int i, int j)
{
  Rgb c;
  const double cell = 64.0 / 6.0;
  const int cx = static_cast<int>((i + 0.5) * cell), cy = static_cast<int>((5 - j + 0.5) * cell);
  for (int y = cy - 2; y < cy + 2; ++y)
    for (int x = cx - 2; x < cx + 2; ++x)
    {
      c.r += f[0 * 4096 + y * 64 + x] / 16.0;
      c.g += f[1 * 4096 + y * 64 + x] / 16.0;
      c.b += f[2 * 4096 + y * 64 + x] / 16.0;
    }
  return c;
}
bool green(const std::vector<uint8_t>& f, int p)
{
  return f[4096 + p] > f[p] + 40 && f[4096 + p] > f[2 * 4096 + p] + 40;
}
}  // namespace

TEST(PointMazeRender, OsmesaFrameShowsWallsFloorAndAgentWhereTheyBelong)
{
  const auto layout = MazeLayout::parse(kMap0);
  PointMazeEnv env({layout}, 1, 0, PointMazePhysics{}, MazeCameraConfig{}, MazeRenderBackend::kMujoco);
  // Agent at the true centre of open cell (3, 1).
  env.reset(state(2.8, 0.8));
  std::vector<uint8_t> f(3 * 64 * 64);
  env.render(f.data());
  for (int i = 0; i < 6; ++i)
    for (int j = 0; j < 6; ++j)
    {
      if (i == 3 && j == 1)
        continue;
      const Rgb c = cellColour(f, i, j);
      if (layout.isWall(i, j))  // walls: rgba (.7 .5 .3), lit
        EXPECT_TRUE(c.r > 150 && c.r > c.b + 60) << "wall cell " << i << "," << j << " rgb " << c.r << " " << c.g << " " << c.b;
      else  // floor: dark blue checker
        EXPECT_TRUE(c.b > c.r + 20 && c.r < 90) << "floor cell " << i << "," << j << " rgb " << c.r << " " << c.g << " " << c.b;
    }
  // The green agent (site radius 0.2 ~ 2 px) sits at the centre of cell (3, 1), and nowhere else.
  double u, v;
  projectToCrop(env.camera(), PointMazeModel(layout, {}, {}).cameraDistance(), 2.8 + 1.2, 0.8 + 1.2, 0, &u, &v);
  const int ax = static_cast<int>(u * 64 / 346), ay = static_cast<int>(v * 64 / 346);
  EXPECT_TRUE(green(f, ay * 64 + ax)) << ax << "," << ay;
  int far_green = 0, near_green = 0;
  for (int p = 0; p < 4096; ++p)
    if (green(f, p))
      (std::hypot(p % 64 - ax, p / 64 - ay) > 4 ? far_green : near_green)++;
  EXPECT_EQ(far_green, 0);
  EXPECT_GE(near_green, 4);
  // Moving the agent one cell changes only pixels near the old and new positions.
  std::vector<uint8_t> g(f.size());
  env.renderAt(0, 2.8, 1.8, g.data());
  int changed_far = 0;
  for (int p = 0; p < 4096; ++p)
    for (int ch = 0; ch < 3; ++ch)
      if (f[ch * 4096 + p] != g[ch * 4096 + p] && std::hypot(p % 64 - ax, p / 64 - ay) > 4 &&
          std::hypot(p % 64 - ax, p / 64 - (ay - 10.67)) > 4)
        ++changed_far;
  EXPECT_EQ(changed_far, 0);
}

TEST(PointMazeRender, FastRendererMatchesMujocoWithinTolerance)
{
  // Stated tolerance of the fast renderer against MuJoCo's OSMesa frame (measured: mean 0.015, max 18):
  // mean |diff| <= 0.1 grey levels per frame, max |diff| <= 32 on any pixel (agent edge pixels only).
  const std::vector<MazeLayout> layouts = {MazeLayout::parse(kMap0), MazeLayout::parse("#O##/OOOO/OO#O/OO#O")};
  PointMazeEnv fast(layouts, 2, 0, {}, {}, MazeRenderBackend::kFast);
  PointMazeEnv mj(layouts, 2, 0, {}, {}, MazeRenderBackend::kMujoco);
  Rng rng(11);
  std::vector<uint8_t> a(3 * 4096), b(3 * 4096);
  double worst_mean = 0;
  int worst_max = 0;
  for (int k = 0; k < 12; ++k)
  {
    const int e = k % 2;
    const auto open = layouts[e].openCells();
    const Cell c = open[rng.uniformInt(0, static_cast<int64_t>(open.size()) - 1)];
    // Anywhere the agent can be, including against walls (the collision radius keeps it 0.1 from a face).
    const double qx = cellCentre(c).x() + rng.uniform(-0.4, 0.4), qy = cellCentre(c).y() + rng.uniform(-0.4, 0.4);
    fast.renderAt(e, qx, qy, a.data());
    mj.renderAt(e, qx, qy, b.data());
    double sum = 0;
    int mx = 0;
    for (size_t p = 0; p < a.size(); ++p)
    {
      const int d = std::abs(static_cast<int>(a[p]) - static_cast<int>(b[p]));
      sum += d;
      mx = std::max(mx, d);
    }
    worst_mean = std::max(worst_mean, sum / a.size());
    worst_max = std::max(worst_max, mx);
  }
  EXPECT_LE(worst_mean, 0.1);
  EXPECT_LE(worst_max, 32);
  RecordProperty("worst_mean_abs_diff", std::to_string(worst_mean));
  RecordProperty("worst_max_abs_diff", std::to_string(worst_max));
  // The background alone is exact.
  fast.renderAt(0, MujocoMazeRenderer::kHiddenQpos, MujocoMazeRenderer::kHiddenQpos, a.data());
  mj.renderAt(0, MujocoMazeRenderer::kHiddenQpos, MujocoMazeRenderer::kHiddenQpos, b.data());
  EXPECT_EQ(a, b);
}

TEST(PointMazeRender, OmittedD4rlVisualsDoNotChangeTheFrame)
{
  const auto layout = MazeLayout::parse(kMap0);
  auto lean = std::make_shared<PointMazeModel>(layout, PointMazePhysics{}, MazeCameraConfig{}, false);
  auto full = std::make_shared<PointMazeModel>(layout, PointMazePhysics{}, MazeCameraConfig{}, true);
  MujocoMazeRenderer rl(lean), rf(full);
  std::vector<uint8_t> a(3 * 4096), b(3 * 4096);
  rl.render(2.0, 2.0, a.data());
  rf.render(2.0, 2.0, b.data());
  EXPECT_EQ(a, b);
}

TEST(PointMazeRender, CropCameraEqualsTheReferenceFullFrameCentre)
{
  // The 346 px crop render must show what the centre of the reference's 500 px frame shows: the 6x6 grid spans the
  // crop exactly (walls reach the crop edges, 346 px / 6 cells).
  MazeCameraConfig cam;
  double u0, v0, u1, v1;
  PointMazeModel model(MazeLayout::parse(kMap0), {}, cam);
  projectToCrop(cam, model.cameraDistance(), 0.5, 6.5, 0.2, &u0, &v0);  // wall-top corners of the grid
  projectToCrop(cam, model.cameraDistance(), 6.5, 0.5, 0.2, &u1, &v1);
  EXPECT_NEAR(u0, 0.0, 3.0);
  EXPECT_NEAR(v0, 0.0, 3.0);
  EXPECT_NEAR(u1, 346.0, 3.0);
  EXPECT_NEAR(v1, 346.0, 3.0);
  EXPECT_NEAR(model.cameraDistance(), 10.7348, 1e-3);  // MuJoCo 2.2's extent of the d4rl model
}

TEST(PointMazeRender, MissingOsmesaIsAClearError)
{
  // In a child process, so that this process's already-loaded OSMesa does not mask the failure.
  const auto r = test::run("PLDM_OSMESA_LIBRARY=/nonexistent/libOSMesa.so " + test::bin("pldm_generate") +
                           " --config " + test::source("config/point_maze/datasets/maze_5maps_tiny.yaml") +
                           " --transitions 500 --store-images --output /tmp/pldm_never_written.npz");
  EXPECT_EQ(r.exit_code, 1) << r.output;
  EXPECT_NE(r.output.find("cannot load the OSMesa library"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("libosmesa6-dev"), std::string::npos) << r.output;
}

TEST(PointMaze, MujocoVersionMatchesTheHeaders)
{
  EXPECT_NO_THROW(checkMujocoVersion());
  EXPECT_EQ(mj_version(), 222);
}

}  // namespace env
}  // namespace pldm
