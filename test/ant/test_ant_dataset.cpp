// Ant U-Maze datasets: the explore protocol, OGBench's row layout, the round trip and the diagnostics.

#include "pldm/data/npz.h"
#include "pldm/envs/ant_umaze/dataset.h"
#include "pldm/envs/ant_umaze/env.h"
#include "pldm/envs/ant_umaze/generator.h"

#include <gtest/gtest.h>

#include <filesystem>

using namespace pldm;
using namespace pldm::data;
namespace fs = std::filesystem;

namespace
{
env::DirectionalExpert untrainedExpert()
{
  methods::SacConfig c;
  c.hidden = 16;
  torch::manual_seed(0);
  return env::DirectionalExpert(c, methods::TanhGaussianActor(29, 8, c));
}

AntDatasetConfig small()
{
  AntDatasetConfig c;
  c.transitions = 5 * 20;
  c.trajectory_length = 20;
  c.seed = 3;
  c.batch = 2;
  return c;
}

std::string tmpFile(const std::string& name)
{
  return (fs::temp_directory_path() / (name + "_" + std::to_string(::getpid()) + ".npz")).string();
}
}  // namespace

TEST(AntDataset, ExploreProtocolRowsAndStarts)
{
  const auto ds = generateAntDataset(small(), untrainedExpert());
  EXPECT_EQ(ds.numEpisodes(), 5);
  EXPECT_EQ(ds.numTransitions(), 100);
  EXPECT_EQ(ds.rowsPerEpisode(), 21);
  const auto maze = env::AntMaze::uMaze();
  for (int64_t e = 0; e < 5; ++e)
  {
    const float* s0 = ds.state(e, 0);
    const auto [i, j] = env::AntMaze::cellOf(s0[0], s0[1]);
    EXPECT_TRUE(maze.isFree(i, j)) << e;
    const Eigen::Vector2d c = env::AntMaze::cellCentre(i, j);
    EXPECT_LE(std::abs(s0[0] - c.x()), 1.0);  // noise 1 x maze_unit / 4
    EXPECT_LE(std::abs(s0[1] - c.y()), 1.0);
    EXPECT_NEAR(s0[2], 0.75, 0.1 + 1e-6);  // a base reset
    for (int t = 0; t < 21; ++t)
      for (int a = 0; a < 8; ++a)
        EXPECT_LE(std::abs(ds.action(e, t)[a]), 1.0f);
  }
  // Consecutive rows are one 10 Hz step apart: the ant moved but not far.
  const float* a = ds.state(0, 3);
  const float* b = ds.state(0, 4);
  EXPECT_LT(std::hypot(b[0] - a[0], b[1] - a[1]), 0.5);
}

TEST(AntDataset, DeterministicForAConfigAndSeeded)
{
  // A config (its batch included: BLAS rounds a row differently in a batch of another size) gives one dataset.
  auto c = small();
  const auto a = generateAntDataset(c, untrainedExpert());
  const auto b = generateAntDataset(c, untrainedExpert());
  EXPECT_EQ(a.observations, b.observations);
  EXPECT_EQ(a.actions, b.actions);
  // Another batch: the same random draws, so the starts agree exactly and the walks only through rounding.
  c.batch = 4;
  const auto e = generateAntDataset(c, untrainedExpert());
  for (int64_t ep = 0; ep < 5; ++ep)
    for (int k = 0; k < 29; ++k)
      EXPECT_EQ(a.state(ep, 0)[k], e.state(ep, 0)[k]) << ep << " " << k;
  c.batch = 2;
  c.seed = 4;
  const auto d = generateAntDataset(c, untrainedExpert());
  EXPECT_NE(a.observations, d.observations);
}

TEST(AntDataset, NoiseFreeActionsAreTheExpertsMode)
{
  auto c = small();
  c.noise = 0.0;
  c.transitions = 20;
  const auto expert = untrainedExpert();
  const auto ds = generateAntDataset(c, expert);
  // Rebuild the policy input of row 0 (direction drawn at step 0 from the episode's stream after the start draws).
  env::AntUMazeEnv env(env::AntMaze::uMaze(), 1, c.seed);
  env.rng(0) = Rng::derive(c.seed, 0);
  const auto cells = env.maze().freeCells();
  const auto [i, j] = cells[static_cast<size_t>(env.rng(0).uniformInt(0, static_cast<int64_t>(cells.size()) - 1))];
  env::noisyCellPoint(env.rng(0), i, j);
  env.baseReset(0);
  double x = env.rng(0).normal(), y = env.rng(0).normal();
  const Eigen::Vector2d d = Eigen::Vector2d(x, y).normalized();
  double s[29];
  for (int k = 0; k < 29; ++k)
    s[k] = ds.state(0, 0)[k];
  auto in = torch::empty({1, 29});
  env::directionalInput(s, d, in.data_ptr<float>());
  const auto mode = expert.act(in);
  for (int a = 0; a < 8; ++a)
    EXPECT_NEAR(ds.action(0, 0)[a], mode[0][a].item<float>(), 1e-6) << a;
}

TEST(AntDataset, RoundTripInOgbenchsLayout)
{
  const auto ds = generateAntDataset(small(), untrainedExpert());
  const auto path = tmpFile("pldm_ant_ds");
  saveAntDataset(path, ds);
  {
    NpzReader r(path);
    for (const char* k : {"observations", "actions", "terminals", "qpos", "qvel", "metadata"})
      EXPECT_TRUE(r.has(k)) << k;
    const auto term = r.read("terminals").toFloat();
    ASSERT_EQ(term.size(), 105u);
    for (size_t k = 0; k < term.size(); ++k)
      EXPECT_EQ(term[k], (k + 1) % 21 == 0 ? 1.0f : 0.0f) << k;
    const auto qpos = r.read("qpos");
    EXPECT_EQ(qpos.shape, (std::vector<int64_t>{105, 15}));
    EXPECT_EQ(qpos.toFloat()[15 * 7 + 3], ds.observations[29 * 7 + 3]);
    EXPECT_EQ(r.read("qvel").toFloat()[14 * 9 + 2], ds.observations[29 * 9 + 15 + 2]);
  }
  const auto back = loadAntDataset(path);
  EXPECT_EQ(back.trajectory_length, 20);
  EXPECT_EQ(back.observations, ds.observations);
  EXPECT_EQ(back.actions, ds.actions);
  EXPECT_EQ(back.metadata.at("config").at("seed"), 3);
  fs::remove(path);
}

TEST(AntDataset, RejectsBadFiles)
{
  const auto path = tmpFile("pldm_ant_bad");
  std::vector<float> obs(6 * 29, 0.0f), act(6 * 8, 0.0f);
  // Episodes of 2 and 4 rows.
  writeNpz(path, {{"observations", NpyArray::fromFloat(obs, {6, 29})},
                  {"actions", NpyArray::fromFloat(act, {6, 8})},
                  {"terminals", NpyArray::fromFloat({0, 1, 0, 0, 0, 1}, {6})}});
  EXPECT_THROW(loadAntDataset(path), DataError);
  // An OGBench-style file of three 2-row episodes, no metadata: read.
  writeNpz(path, {{"observations", NpyArray::fromFloat(obs, {6, 29})},
                  {"actions", NpyArray::fromFloat(act, {6, 8})},
                  {"terminals", NpyArray::fromFloat({0, 1, 0, 1, 0, 1}, {6})}});
  EXPECT_EQ(loadAntDataset(path).numEpisodes(), 3);
  EXPECT_EQ(loadAntDataset(path).trajectory_length, 1);
  // Wrong widths and a missing member.
  writeNpz(path, {{"observations", NpyArray::fromFloat(std::vector<float>(6 * 4), {6, 4})},
                  {"actions", NpyArray::fromFloat(act, {6, 8})},
                  {"terminals", NpyArray::fromFloat({0, 1, 0, 1, 0, 1}, {6})}});
  EXPECT_THROW(loadAntDataset(path), DataError);
  writeNpz(path, {{"observations", NpyArray::fromFloat(obs, {6, 29})}});
  EXPECT_THROW(loadAntDataset(path), DataError);
  fs::remove(path);
}

TEST(AntDataset, Diagnostics)
{
  // Two hand-made 11-row episodes: one walks from cell (1, 3) into the corner cell (2, 3), one stays in (1, 1).
  AntDataset ds;
  ds.trajectory_length = 10;
  ds.observations.assign(2 * 11 * 29, 0.0f);
  ds.actions.assign(2 * 11 * 8, 0.0f);
  for (int t = 0; t < 11; ++t)
  {
    float* a = &ds.observations[static_cast<size_t>(t * 29)];
    a[0] = 8.0f;
    a[1] = 0.4f * t;  // y from 0 to 4: crosses y = 2 into row 2
    a[2] = 0.5f;
    float* b = &ds.observations[static_cast<size_t>((11 + t) * 29)];
    b[2] = t < 5 ? 0.5f : 0.1f;  // unhealthy for the last 6 rows
  }
  const auto st = antDatasetStats(ds);
  EXPECT_EQ(st.episodes, 2);
  EXPECT_DOUBLE_EQ(st.corner_crossing_fraction, 0.5);
  EXPECT_NEAR(st.mean_displacement_10, 0.5 * 4.0, 1e-5);
  EXPECT_NEAR(st.healthy_fraction, 16.0 / 22.0, 1e-12);
  EXPECT_EQ(st.cell_visits[1][1], 11);
  EXPECT_EQ(st.cell_visits[2][3] + st.cell_visits[1][3], 11);
}

#include "pldm/builtins.h"
#include "pldm/train/trainer.h"
#include "test_util.h"

#include <fstream>
#include <set>

TEST(AntTools, GenerateTrainAndEvaluate)
{
  pldm::test::TempDir dir;
  {
    methods::SacConfig c;
    c.hidden = 16;
    env::DirectionalExpert::save(dir.file("expert.pt"), methods::SacAgent(29, 8, c, 1));
  }
  std::ofstream(dir.file("ds.yaml")) << "env: ant_umaze\nname: tiny\ntransitions: 120\ntrajectory_length: 20\n"
                                        "expert: expert.pt\nbatch: 3\n";
  auto r = pldm::test::run(pldm::test::bin("pldm_generate") + " --config " + dir.file("ds.yaml") + " --output " +
                           dir.file("d.npz"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("\"episodes\":6"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("corner_crossing_fraction"), std::string::npos) << r.output;
  const auto ds = loadAntDataset(dir.file("d.npz"));
  EXPECT_EQ(ds.numTransitions(), 120);
  EXPECT_EQ(ds.metadata.at("config").at("batch"), 3);
  // A bad knob names itself; a missing expert names the file.
  std::ofstream(dir.file("bad.yaml")) << "env: ant_umaze\ntrajectory_lenght: 20\nexpert: expert.pt\n";
  r = pldm::test::run(pldm::test::bin("pldm_generate") + " --config " + dir.file("bad.yaml") + " --output " +
                      dir.file("e.npz"));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find("trajectory_lenght"), std::string::npos) << r.output;
  std::ofstream(dir.file("noexp.yaml")) << "env: ant_umaze\nexpert: none.pt\n";
  r = pldm::test::run(pldm::test::bin("pldm_generate") + " --config " + dir.file("noexp.yaml") + " --output " +
                      dir.file("e.npz"));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find("none.pt: no such Ant expert file"), std::string::npos) << r.output;

  // A small PLDM on it (the faithful encoder, a narrow 2-member predictor), then the evaluator on 2 short trials.
  std::ofstream(dir.file("train.yaml"))
      << "env: ant_umaze\ndata: {dataset: " << dir.file("d.npz") << "}\n"
      << "loader: {window: 5, batch_size: 8, normalize: false}\n"
      << "model: {encoder: ant_mlp, predictor: ant_mlp, action_dim: 8, proprio_dim: 27, hidden: 32, ensemble: 2}\n"
      << "loss: {std: 26.2, cov: 0.5, sim_t: 8.1, idm: 0.58, vicreg_channels: 256}\n"
      << "optim: {base_lr: 0.003, epochs: 1, max_steps: 12}\nrun: {log_every: 4, checkpoint_every: 6}\n"
      << "probe: {epochs: 1, batches_per_epoch: 2, eval_batches: 1}\n";
  r = pldm::test::run(pldm::test::bin("pldm_train") + " --config " + dir.file("train.yaml") + " --output " +
                      dir.file("run"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("\"steps\":12"), std::string::npos) << r.output;
  std::ofstream(dir.file("eval.yaml"))
      << "planner: {num_samples: 16, noise_sigma: 5.0, lambda: 0.0025, max_horizon: 4, max_step: 2.8285,\n"
      << "  costs: [{type: goal, weight: 1.0}, {type: uncertainty, weight: 1.0, gamma: 0.9}]}\n"
      << "eval: {trials: 2, max_steps: 6, batch_envs: 2, seed: 3}\n";
  r = pldm::test::run(pldm::test::bin("pldm_eval") + " --checkpoint " + dir.file("run/checkpoint.pt") + " --config " +
                      dir.file("eval.yaml") + " --output " + dir.file("report.json"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  std::ifstream in(dir.file("report.json"));
  const auto report = nlohmann::json::parse(in);
  EXPECT_EQ(report.at("episodes"), 2) << report.dump().substr(0, 2000);
  EXPECT_EQ(report.at("env"), "ant_umaze");
  const auto& groups = report.at("runs").at(0).at("groups");
  EXPECT_TRUE(groups.contains("A") && groups.contains("B")) << groups.dump();
  EXPECT_EQ(groups.at("A").at("episodes"), 1);
  // A goal-conditioned baseline on the same data: the state is its networks' vector input.
  std::ofstream(dir.file("hiql.yaml"))
      << "env: ant_umaze\nmethod: hiql\ndata: {dataset: " << dir.file("d.npz") << "}\n"
      << "loader: {batch_size: 16, normalize: false}\noptim: {base_lr: 3.0e-4, max_steps: 6}\n"
      << "run: {log_every: 3, checkpoint_every: 6}\nhiql: {encoder: none, hidden: 32, depth: 2, subgoal_steps: 5}\n";
  r = pldm::test::run(pldm::test::bin("pldm_train") + " --config " + dir.file("hiql.yaml") + " --output " +
                      dir.file("hiql"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  r = pldm::test::run(pldm::test::bin("pldm_eval") + " --checkpoint " + dir.file("hiql/checkpoint.pt") + " --config " +
                      dir.file("eval.yaml") + " --output " + dir.file("hiql.json"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  // A model of the wrong environment is refused by name.
  std::ofstream(dir.file("wrong.yaml")) << "env: ant_umaze\ndata: {dataset: " << dir.file("d.npz") << "}\n"
                                        << "model: {encoder: impala}\n";
  r = pldm::test::run(pldm::test::bin("pldm_train") + " --config " + dir.file("wrong.yaml") + " --output " +
                      dir.file("run2"));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find("ant_mlp"), std::string::npos) << r.output;
}

namespace
{
/// Reading the shipped configs needs the environments and methods registered, as the tools do first.
const bool kRegistered = (pldm::registerBuiltins(), true);
}  // namespace

TEST(AntTools, ShippedPldmConfigsTrainThePredictionOfEveryLatentDim)
{
  // The paper compares whole predicted latents; `sim` alone sees only the VICReg channels (the xy embedding), so
  // each Ant config must add the 27 passed-through dims through `propio`, weighted so that every dim counts once.
  int n = 0;
  for (const auto& e : std::filesystem::directory_iterator(pldm::test::source("config/ant_umaze/train")))
  {
    if (e.path().extension() != ".yaml")
      continue;
    SCOPED_TRACE(e.path().string());
    const auto c = train::TrainConfig::fromFile(e.path().string());
    if (c.method != "pldm")
      continue;
    const double xy = c.model.xy_embed, passed = c.model.proprio_dim;
    EXPECT_EQ(c.loss.vicreg_channels, c.model.xy_embed);
    EXPECT_NEAR(c.loss.sim / c.loss.propio, xy / passed, 2e-3 * xy / passed);
    EXPECT_NEAR(c.loss.sim + c.loss.propio, 1.0, 1e-3);
    ++n;
  }
  EXPECT_GE(n, 5);  // the paper's five lengths
}

TEST(AntTools, ShippedBaselineConfigsParse)
{
  std::set<std::string> methods;
  for (const auto& e : std::filesystem::directory_iterator(pldm::test::source("config/ant_umaze/train/baselines")))
  {
    SCOPED_TRACE(e.path().string());
    const auto c = train::TrainConfig::fromFile(e.path().string());
    EXPECT_EQ(c.env, "ant_umaze");
    EXPECT_GT(c.optim.max_steps, 0);
    methods.insert(c.method);
  }
  EXPECT_EQ(methods, (std::set<std::string>{"crl", "gcbc", "gciql", "hilp", "hiql"}));
}
