// The trainer end to end: the LR schedule, a short run that lowers the loss without collapse, checkpoint round
// trips and every bad checkpoint, and SIGKILL + --resume on a real pldm_train process.

#include "pldm/envs/two_rooms/env.h"
#include "pldm/train/trainer.h"
#include "../core/test_util.h"

#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <random>
#include <sstream>
#include <fstream>
#include <iostream>
#include <thread>

namespace pldm
{
namespace train
{
namespace
{
TrainConfig tinyConfig()
{
  return TrainConfig::fromFile(test::source("test/data/tiny_train.yaml"));
}

using test::errorOf;

double lastCsvTotal(const std::string& csv)
{
  std::ifstream in(csv);
  std::string header, line, last;
  std::getline(in, header);
  while (std::getline(in, line))
    last = line;
  // column index of "total"
  std::vector<std::string> cols, vals;
  std::stringstream hs(header), ls(last);
  std::string tok;
  while (std::getline(hs, tok, ','))
    cols.push_back(tok);
  while (std::getline(ls, tok, ','))
    vals.push_back(tok);
  for (size_t i = 0; i < cols.size(); ++i)
    if (cols[i] == "total")
      return std::stod(vals.at(i));
  return NAN;
}
}  // namespace

TEST(Trainer, LearningRateScheduleFollowsTheReference)
{
  OptimConfig o;
  o.base_lr = 0.0007;
  const int64_t total = 1000;
  const double peak = 0.0007 * 64 / 256;
  EXPECT_DOUBLE_EQ(learningRate(o, 64, 0, total), 0.0);
  EXPECT_NEAR(learningRate(o, 64, 50, total), peak / 2, 1e-12);  // linear warm-up over 10 %
  EXPECT_NEAR(learningRate(o, 64, 100, total), peak, 1e-12);
  EXPECT_NEAR(learningRate(o, 64, 1000, total), 0.001 * peak, 1e-12);  // cosine to 0.1 % of the peak
  EXPECT_GT(learningRate(o, 64, 1500, total), learningRate(o, 64, 1000, total));  // the extra epoch rebounds
}

TEST(Trainer, ShortRunLowersTheLossAndDoesNotCollapse)
{
  test::TempDir dir;
  Trainer t(tinyConfig(), dir.file("run"), false);
  std::vector<TrainProgress> log;
  const auto r = t.run(nullptr, [&](const TrainProgress& p) { log.push_back(p); });
  ASSERT_EQ(r.steps, 240);
  ASSERT_GE(log.size(), 3u);
  EXPECT_LT(log.back().losses.at("total"), 0.8 * log.front().losses.at("total"));
  EXPECT_LT(log.back().losses.at("sim"), log.front().losses.at("sim"));
  EXPECT_GT(log.back().embedding_std, 0.05);
  EXPECT_GT(log.back().steps_per_s, 0.0);
  // Outputs: checkpoint, CSV log with one row per log step, the resolved config.
  EXPECT_TRUE(std::filesystem::exists(dir.file("run/checkpoint.pt")));
  EXPECT_TRUE(std::filesystem::exists(dir.file("run/config.json")));
  EXPECT_NEAR(lastCsvTotal(dir.file("run/losses.csv")), log.back().losses.at("total"), 1e-4);

  // Round trip: the loaded model computes what the trained one does.
  LoadedModel lm = loadModel(dir.file("run/checkpoint.pt"));
  EXPECT_EQ(lm.meta.step, 240);
  EXPECT_EQ(lm.meta.config.at("model").at("latent_dim"), 16);
  EXPECT_GT(lm.meta.normalizer.state_std[1], 0.2f);
  EXPECT_EQ(env::trainedGeometry(lm.meta.config).toJson(), env::TwoRoomsGeometry().toJson());  // recorded for evaluators
  torch::manual_seed(3);
  const auto x = torch::randn({5, 2, 65, 65});
  const auto a = torch::randn({4, 5, 2});
  LoadedModel again = loadModel(dir.file("run/checkpoint.pt"));
  torch::NoGradGuard ng;
  auto z1 = lm.model->rollout(0, lm.model->encode(x), a);
  auto z2 = again.model->rollout(0, again.model->encode(x), a);
  EXPECT_TRUE(torch::equal(z1, z2));

  // Never overwrite a run without --resume.
  EXPECT_NE(errorOf([&] { Trainer(tinyConfig(), dir.file("run"), false); }).find("already exists"), std::string::npos);
}

TEST(Trainer, KeepEveryLeavesOneLoadableSnapshotPerMultiple)
{
  test::TempDir dir;
  auto cfg = tinyConfig();
  cfg.optim.max_steps = 100;
  cfg.run.checkpoint_every = 1000;  // snapshots do not wait for a checkpoint step
  cfg.run.keep_every = 30;
  Trainer(cfg, dir.file("run"), false).run();
  std::vector<std::string> names;
  for (const auto& e : std::filesystem::directory_iterator(dir.file("run/snapshots")))
    names.push_back(e.path().filename().string());
  std::sort(names.begin(), names.end());
  EXPECT_EQ(names, (std::vector<std::string>{"step_00000030.pt", "step_00000060.pt", "step_00000090.pt"}));
  EXPECT_EQ(loadModel(dir.file("run/snapshots/step_00000060.pt")).meta.step, 60);
  EXPECT_EQ(loadModel(dir.file("run/checkpoint.pt")).meta.step, 100);
}

TEST(Trainer, BadCheckpointsGetClearErrors)
{
  test::TempDir dir;
  auto cfg = tinyConfig();
  cfg.optim.max_steps = 40;
  Trainer(cfg, dir.file("run"), false).run();
  const std::string good = dir.file("run/checkpoint.pt");

  EXPECT_NE(errorOf([&] { loadModel(dir.file("missing.pt")); }).find("no such checkpoint"), std::string::npos);
  std::ofstream(dir.file("text.pt")) << "not a checkpoint";
  EXPECT_NE(errorOf([&] { loadModel(dir.file("text.pt")); }).find("not a readable pldm checkpoint"), std::string::npos);

  std::filesystem::copy_file(good, dir.file("trunc.pt"));
  std::filesystem::resize_file(dir.file("trunc.pt"), std::filesystem::file_size(good) / 2);
  EXPECT_NE(errorOf([&] { loadModel(dir.file("trunc.pt")); }).find("truncated or corrupt"), std::string::npos);

  // Flip bytes in the middle (weights): the zip CRC or our checksum must catch it.
  std::filesystem::copy_file(good, dir.file("corrupt.pt"));
  {
    std::fstream f(dir.file("corrupt.pt"), std::ios::in | std::ios::out | std::ios::binary);
    f.seekp(static_cast<std::streamoff>(std::filesystem::file_size(good) / 2));
    const char junk[16] = {};
    f.write(junk, 16);
  }
  const std::string corrupt = errorOf([&] { loadModel(dir.file("corrupt.pt")); });
  EXPECT_FALSE(corrupt.empty());
  EXPECT_NE(corrupt.find("corrupt"), std::string::npos) << corrupt;

  // Another format version.
  {
    torch::serialize::OutputArchive ar;
    ar.write("format_version", torch::tensor(static_cast<int64_t>(99)));
    ar.write("meta", torch::zeros({2}, torch::kUInt8));
    ar.save_to(dir.file("v99.pt"));
  }
  EXPECT_NE(errorOf([&] { loadModel(dir.file("v99.pt")); }).find("format version 99"), std::string::npos);

  // A config whose architecture differs cannot resume this checkpoint.
  auto other = tinyConfig();
  other.model.latent_dim = 24;
  const std::string mismatch = errorOf([&] { Trainer(other, dir.file("run"), true); });
  EXPECT_NE(mismatch.find("model.latent_dim"), std::string::npos) << mismatch;

  EXPECT_NE(errorOf([&] { Trainer(tinyConfig(), dir.file("fresh"), true); }).find("no checkpoint to resume"),
            std::string::npos);
}

TEST(Trainer, SigkillThenResumeReachesTheSameLoss)
{
  test::TempDir dir;
  const std::string train = test::bin("pldm_train");
  const std::string cfg = test::source("test/data/tiny_train.yaml");
  // Uninterrupted reference run.
  auto a = test::run(train + " --config " + cfg + " --output " + dir.file("a"));
  ASSERT_EQ(a.exit_code, 0) << a.output;

  // Killed run: SIGKILL once a mid-run checkpoint exists, then --resume.
  const pid_t pid = fork();
  ASSERT_GE(pid, 0);
  if (pid == 0)
  {
    const std::string out = dir.file("b");
    const std::string log = dir.file("b.log");
    freopen(log.c_str(), "w", stderr);
    freopen(log.c_str(), "a", stdout);
    execl(train.c_str(), train.c_str(), "--config", cfg.c_str(), "--output", out.c_str(), static_cast<char*>(nullptr));
    _exit(127);
  }
  int64_t killed_at = -1;
  for (int i = 0; i < 1200 && killed_at < 0; ++i)
  {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    if (!std::filesystem::exists(dir.file("b/checkpoint.pt")))
      continue;
    try
    {
      const auto m = readCheckpointMeta(dir.file("b/checkpoint.pt"));
      if (m.step >= 80)
      {
        kill(pid, SIGKILL);
        killed_at = m.step;
      }
    }
    catch (const std::exception&)
    {
      // a checkpoint being renamed into place: try again
    }
  }
  int status = 0;
  waitpid(pid, &status, 0);
  ASSERT_GT(killed_at, 0) << "no checkpoint appeared";
  ASSERT_TRUE(WIFSIGNALED(status)) << "the trainer finished before it could be killed";
  const auto before = readCheckpointMeta(dir.file("b/checkpoint.pt"));
  EXPECT_LT(before.step, 240);  // work up to the last checkpoint survived; the kill was mid-run

  auto b = test::run(train + " --config " + cfg + " --output " + dir.file("b") + " --resume");
  ASSERT_EQ(b.exit_code, 0) << b.output;
  EXPECT_NE(b.output.find("resuming"), std::string::npos) << b.output;
  const double la = lastCsvTotal(dir.file("a/losses.csv")), lb = lastCsvTotal(dir.file("b/losses.csv"));
  EXPECT_NEAR(lb, la, 1e-3 * std::fabs(la)) << "uninterrupted " << la << " vs resumed " << lb;
  // The CSV has each logged step once.
  std::ifstream in(dir.file("b/losses.csv"));
  std::string line;
  std::getline(in, line);
  std::set<std::string> steps;
  int rows = 0;
  while (std::getline(in, line))
  {
    steps.insert(line.substr(0, line.find(',')));
    ++rows;
  }
  EXPECT_EQ(static_cast<int>(steps.size()), rows);
  EXPECT_EQ(rows, 240 / 40);
}

TEST(Trainer, ShippedConfigsParse)
{
  int n = 0;
  for (const auto& e : std::filesystem::directory_iterator(test::source("config/two_rooms/train")))
  {
    if (e.path().extension() != ".yaml")
      continue;
    SCOPED_TRACE(e.path().string());
    const auto c = TrainConfig::fromFile(e.path().string());
    EXPECT_EQ(c.name + ".yaml", e.path().filename().string());
    EXPECT_TRUE(std::filesystem::exists(c.generate)) << c.generate;
    ++n;
  }
  EXPECT_EQ(n, 20);  // the paper's 19 Two-Rooms settings + fast.yaml
  const auto f = TrainConfig::fromFile(test::source("config/two_rooms/train/seqlen33_3M.yaml"));
  EXPECT_DOUBLE_EQ(f.optim.base_lr, 0.0007);  // the YAML's value wins over the paper's 0.0014
  EXPECT_EQ(f.model.encoder, "impala");
}

TEST(Trainer, BadTrainingConfigsNameTheKey)
{
  test::TempDir dir;
  auto err = [&](const std::string& yaml) {
    std::ofstream(dir.file("c.yaml")) << yaml;
    return errorOf([&] { TrainConfig::fromFile(dir.file("c.yaml")); });
  };
  EXPECT_NE(err("data: {generate: x.yaml}\noptim: {base_lr: -1}\n").find("optim.base_lr"), std::string::npos);
  EXPECT_NE(err("data: {generate: x.yaml}\nloss: {std: -2}\n").find("loss.std"), std::string::npos);
  EXPECT_NE(err("data: {generate: x.yaml}\nloss: {reduction: median}\n").find("loss.reduction"), std::string::npos);
  EXPECT_NE(err("data: {generate: x.yaml}\nrun: {thread: 2}\n").find("unknown config key(s): run.thread"), std::string::npos);
  EXPECT_NE(err("loader: {window: 16}\n").find("data.dataset"), std::string::npos);
  EXPECT_NE(err("data: {generate: x.yaml}\nrun: {device: gpu0}\n").find("run.device"), std::string::npos);
  if (!torch::cuda::is_available())
  {
    EXPECT_NE(err("data: {generate: x.yaml}\nrun: {device: cuda}\n").find("no usable CUDA device"), std::string::npos);
  }
  EXPECT_NE(err("data: {generate: x.yaml}\nmodel: {encoder: menet6, predictor: conv}\n").find("not a Two-Rooms encoder"),
            std::string::npos);
  // An action chunk must divide a training window's actions (16 frames: 15 actions).
  EXPECT_NE(err("data: {generate: x.yaml}\nloader: {window: 16}\nmodel: {encoder: fast_cnn, predictor: mlp, "
                "action_chunk: 4}\n").find("model.action_chunk"), std::string::npos);
  EXPECT_EQ(err("data: {generate: x.yaml}\nloader: {window: 16}\nmodel: {encoder: fast_cnn, predictor: mlp, "
                "action_chunk: 5}\n"), "");
}

TEST(Trainer, EverySettingIsDeclaredOnceWithADocAndARange)
{
  auto checkRows = [](const auto& rows, size_t n, const char* table) {
    EXPECT_EQ(rows.size(), n) << table;
    for (const auto& r : rows)
    {
      EXPECT_FALSE(r.doc.empty()) << table << "." << r.name;
      EXPECT_EQ(r.why(r.def), "") << table << "." << r.name;
    }
  };
  checkRows(OptimConfig::params().all(), 7u, "optim");
  checkRows(RunConfig::params().all(), 9u, "run");
  checkRows(ProbeConfig::params().all(), 6u, "probe");
  checkRows(data::LoaderConfig::params().all(), 6u, "loader");

  // The stored JSON keeps its types: checkpoints hold it and sweeps hash it, so the seeds stay unsigned.
  const auto j = tinyConfig().toJson();
  EXPECT_TRUE(j.at("run").at("seed").is_number_unsigned());
  EXPECT_TRUE(j.at("loader").at("seed").is_number_unsigned());
  EXPECT_TRUE(j.at("run").at("normalizer_frames").is_number_integer());
  EXPECT_TRUE(j.at("optim").at("base_lr").is_number_float());
  EXPECT_TRUE(j.at("probe").at("enabled").is_boolean());
  EXPECT_EQ(j.at("run").size(), RunConfig::params().all().size());
  EXPECT_EQ(j.at("optim").size(), OptimConfig::params().all().size());
  EXPECT_EQ(j.at("probe").size(), ProbeConfig::params().all().size());
  EXPECT_EQ(j.at("loader").size(), data::LoaderConfig::params().all().size());

  // Reading a section's JSON back gives the same settings.
  RunConfig r;
  r.seed = static_cast<uint64_t>(std::numeric_limits<int64_t>::max());
  r.normalizer_frames = 777;
  const auto back = RunConfig::fromConfig(ConfigNode::loadString(r.toJson().dump(), "run.json"));
  EXPECT_EQ(back.seed, r.seed);
  EXPECT_EQ(back.toJson(), r.toJson());
  ProbeConfig p;
  p.hidden = 64;
  EXPECT_EQ(ProbeConfig::fromConfig(ConfigNode::loadString(p.toJson().dump(), "probe.json")).hidden, 64);

  // A value out of a row's range names the key.
  test::TempDir dir;
  auto err = [&](const std::string& yaml) {
    std::ofstream(dir.file("c.yaml")) << yaml;
    return errorOf([&] { TrainConfig::fromFile(dir.file("c.yaml")); });
  };
  EXPECT_NE(err("data: {generate: x.yaml}\nrun: {threads: 0}\n").find("run.threads"), std::string::npos);
  EXPECT_NE(err("data: {generate: x.yaml}\nrun: {seed: -1}\n").find("run.seed"), std::string::npos);
  EXPECT_NE(err("data: {generate: x.yaml}\noptim: {epochs: 0}\n").find("optim.epochs"), std::string::npos);
  EXPECT_NE(err("data: {generate: x.yaml}\nprobe: {hidden: 4}\n").find("probe.hidden"), std::string::npos);
  EXPECT_NE(err("data: {generate: x.yaml}\nloader: {window: 1}\n").find("loader.window"), std::string::npos);
}

}  // namespace train
}  // namespace pldm

namespace pldm
{
namespace train
{
namespace
{
std::string slurp(const std::string& path)
{
  std::ifstream in(path);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

/// losses.csv without its steps_per_s column.
std::vector<std::string> lossColumns(const std::string& csv)
{
  std::ifstream in(csv);
  std::vector<std::string> rows;
  for (std::string line; std::getline(in, line);)
  {
    std::stringstream ss(line);
    std::string cell, row;
    for (int col = 0; std::getline(ss, cell, ','); ++col)
      if (col != 2)
        row += cell + ",";
    rows.push_back(row);
  }
  return rows;
}

/// Starts `argv` as a child with its output in `log`; returns its pid.
pid_t spawn(const std::vector<std::string>& argv, const std::string& log)
{
  const pid_t pid = fork();
  if (pid == 0)
  {
    freopen(log.c_str(), "a", stderr);
    freopen(log.c_str(), "a", stdout);
    std::vector<char*> args;
    for (const auto& a : argv)
      args.push_back(const_cast<char*>(a.c_str()));
    args.push_back(nullptr);
    execv(args[0], args.data());
    _exit(127);
  }
  return pid;
}

/// Waits up to `ms` for `pid`; true if it ended by itself (its exit status in `status`).
bool waitFor(pid_t pid, int ms, int& status)
{
  for (int t = 0; t < ms; t += 5)
  {
    if (waitpid(pid, &status, WNOHANG) == pid)
      return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return false;
}
}  // namespace

// The soak (about a minute on 2 cores; also `scripts/soak.sh trainer`): SIGKILL at 20 random moments of one training
// run (at start-up, mid-step, mid-checkpoint), each followed by --resume (or a fresh start while no checkpoint
// exists yet). The final weights must equal an uninterrupted run's bit for bit.
TEST(TrainerSoak, TwentyRandomSigkillsThenResumeEqualAnUninterruptedRun)
{
  test::TempDir dir;
  const std::string train = test::bin("pldm_train"), cfg = test::source("test/data/tiny_train.yaml");
  const std::vector<std::string> base = {train, "--config", cfg, "--max-steps", "2400"};
  auto args = [&](const std::string& out, bool resume) {
    auto a = base;
    a.insert(a.end(), {"--output", dir.file(out)});
    if (resume)
      a.push_back("--resume");
    return a;
  };

  // The uninterrupted run, timed: start-up (data, normaliser) until its first checkpoint, then training.
  using Clock = std::chrono::steady_clock;
  auto msSince = [](Clock::time_point t) {
    return static_cast<int>(std::chrono::duration_cast<std::chrono::milliseconds>(Clock::now() - t).count());
  };
  const auto t0 = Clock::now();
  const pid_t ref = spawn(args("a", false), dir.file("a.log"));
  int status = 0, startup_ms = -1;
  while (!waitFor(ref, 5, status))
    if (startup_ms < 0 && std::filesystem::exists(dir.file("a/checkpoint.pt")))
      startup_ms = msSince(t0);
  ASSERT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << slurp(dir.file("a.log"));
  const int run_ms = msSince(t0);
  ASSERT_GT(startup_ms, 0) << "no checkpoint appeared before the run ended";

  // The first 4 kills land in start-up. Kill k >= 4 waits until the checkpoint has reached step 120 (k - 3), then
  // comes after a random share of a 40th of the training, so it lands mid-step or mid-checkpoint. The schedule
  // follows the run's progress, not the clock alone, so a loaded machine cannot push every kill early; 20 kills
  // cover at most 1920 of the 2400 steps.
  std::mt19937 rng(2026);
  std::uniform_int_distribution<int> startup_life(startup_ms / 2, startup_ms);
  std::uniform_int_distribution<int> extra(1, std::max(2, (run_ms - startup_ms) / 40));
  int kills = 0, attempts = 0, resumes = 0;
  std::vector<int64_t> killed_after;  // the step of the checkpoint each kill left behind
  const std::string ckpt = dir.file("b/checkpoint.pt");
  auto checkpointStep = [&] { return std::filesystem::exists(ckpt) ? readCheckpointMeta(ckpt).step : 0; };
  bool finished = false;
  while (!finished)
  {
    ASSERT_LT(++attempts, 200) << "the run never finished";
    const bool resume = std::filesystem::exists(ckpt);
    resumes += resume;
    const pid_t pid = spawn(args("b", resume), dir.file("b.log"));
    if (kills >= 20)
      finished = waitFor(pid, 600000, status);
    else if (kills < 4)
      finished = waitFor(pid, startup_life(rng), status);
    else
    {
      const int64_t target = 120 * (kills - 3);
      while (!(finished = waitFor(pid, 20, status)) && checkpointStep() < target)
      {
      }
      if (!finished)
        finished = waitFor(pid, extra(rng), status);
    }
    if (!finished)
    {
      kill(pid, SIGKILL);
      waitpid(pid, &status, 0);
      ++kills;
      killed_after.push_back(std::filesystem::exists(ckpt) ? readCheckpointMeta(ckpt).step : 0);
      continue;
    }
    ASSERT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << slurp(dir.file("b.log"));
  }
  EXPECT_EQ(kills, 20) << "the run finished before 20 kills";
  // The kills fell throughout the run: most attempts resumed a checkpoint, and some were killed well into it.
  EXPECT_GE(resumes, 10);
  ASSERT_FALSE(killed_after.empty());
  EXPECT_GE(*std::max_element(killed_after.begin(), killed_after.end()), 400) << "all kills fell early";
  EXPECT_LT(*std::max_element(killed_after.begin(), killed_after.end()), 2400);
  std::string steps;
  for (int64_t k : killed_after)
    steps += std::to_string(k) + " ";
  RecordProperty("checkpoint_step_at_each_kill", steps);
  std::cout << "checkpoint step at each kill: " << steps << "\n";

  const LoadedModel a = loadModel(dir.file("a/checkpoint.pt")), b = loadModel(ckpt);
  EXPECT_EQ(b.meta.step, a.meta.step);
  const auto pa = a.model->named_parameters(), pb = b.model->named_parameters();
  ASSERT_EQ(pa.size(), pb.size());
  for (const auto& p : pa)
    EXPECT_TRUE(torch::equal(p.value(), pb[p.key()])) << p.key() << " differs after " << kills << " kills";
  // The logged losses too (steps_per_s, a timing, aside): every step once, each value as uninterrupted.
  EXPECT_EQ(lossColumns(dir.file("b/losses.csv")), lossColumns(dir.file("a/losses.csv")));
}

}  // namespace train
}  // namespace pldm
