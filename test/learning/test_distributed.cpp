// Data-parallel training over c10d's Gloo backend: reading the launcher's variables, the collectives on the loopback,
// the loaders' and the goal sampler's shards, and pldm_train as two processes: the parameters of one process with
// the same global batch, a rank that dies, a resume at another world size and bad rendezvous settings.

#include "pldm/data/loader_config.h"
#include "pldm/methods/gcrl/goal_sampler.h"
#include "pldm/methods/gcrl/method.h"
#include "pldm/train/checkpoint.h"
#include "pldm/train/distributed.h"
#include "../core/test_util.h"

#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <future>
#include <map>
#include <thread>

namespace pldm
{
namespace
{
using train::DistributedError;
using train::ProcessGroupConfig;

ProcessGroupConfig fromVars(const std::map<std::string, std::string>& vars)
{
  return ProcessGroupConfig::fromEnvironment([&](const char* name) -> const char* {
    const auto it = vars.find(name);
    return it == vars.end() ? nullptr : it->second.c_str();
  });
}

std::string errorFromVars(const std::map<std::string, std::string>& vars)
{
  return test::errorOf<DistributedError>([&] { fromVars(vars); });
}

TEST(Distributed, TheLauncherVariablesSayWhichRankThisIs)
{
  // torchrun's.
  auto c = fromVars({{"WORLD_SIZE", "4"}, {"RANK", "2"}, {"LOCAL_RANK", "0"}, {"MASTER_ADDR", "n1"},
                     {"MASTER_PORT", "29500"}, {"PLDM_DIST_TIMEOUT", "30"}});
  EXPECT_TRUE(c.distributed());
  EXPECT_EQ(c.source, "torchrun");
  EXPECT_EQ(c.rank, 2);
  EXPECT_EQ(c.world_size, 4);
  EXPECT_EQ(c.master_addr, "n1");
  EXPECT_EQ(c.master_port, 29500);
  EXPECT_EQ(c.timeout_s, 30);
  // srun's: the first host of the step's node list, and a port both tasks derive from the job.
  c = fromVars({{"SLURM_STEP_NUM_TASKS", "2"}, {"SLURM_PROCID", "1"}, {"SLURM_LOCALID", "1"},
                {"SLURM_STEP_NODELIST", "cpu[07-08]"}, {"SLURM_JOB_ID", "1234"}, {"SLURM_STEP_ID", "0"}});
  EXPECT_EQ(c.source, "slurm");
  EXPECT_EQ(c.rank, 1);
  EXPECT_EQ(c.local_rank, 1);
  EXPECT_EQ(c.master_addr, "cpu07");
  EXPECT_EQ(c.master_port, 20000 + 1234 * 7 % 20000);
  EXPECT_EQ(c.timeout_s, 300);
  // A batch script's own shell (SLURM_NTASKS, no job step) and WORLD_SIZE=1 are one process.
  EXPECT_FALSE(fromVars({{"SLURM_NTASKS", "2"}, {"SLURM_PROCID", "0"}, {"SLURM_JOB_ID", "5"}}).distributed());
  EXPECT_FALSE(fromVars({{"WORLD_SIZE", "1"}}).distributed());
  EXPECT_FALSE(fromVars({}).distributed());
}

TEST(Distributed, BadLauncherVariablesNameThemselves)
{
  const std::map<std::string, std::string> good = {
      {"WORLD_SIZE", "2"}, {"RANK", "0"}, {"MASTER_ADDR", "127.0.0.1"}, {"MASTER_PORT", "29500"}};
  for (const char* missing : {"RANK", "MASTER_ADDR", "MASTER_PORT"})
  {
    auto v = good;
    v.erase(missing);
    EXPECT_NE(errorFromVars(v).find(missing), std::string::npos) << missing;
  }
  for (const auto& [name, value] : std::vector<std::pair<std::string, std::string>>{
           {"RANK", "2"}, {"MASTER_PORT", "abc"}, {"MASTER_PORT", "70000"}, {"WORLD_SIZE", "0"},
           {"PLDM_DIST_TIMEOUT", "-1"}})
  {
    auto v = good;
    v[name] = value;
    const std::string e = errorFromVars(v);
    EXPECT_NE(e.find(name + "=`" + value + "`"), std::string::npos) << name << "=" << value << ": " << e;
  }
  EXPECT_NE(errorFromVars({{"SLURM_STEP_NUM_TASKS", "2"}, {"SLURM_PROCID", "0"}}).find("SLURM_STEP_NODELIST"),
            std::string::npos);
}

TEST(Distributed, TheFirstHostOfASlurmNodeList)
{
  EXPECT_EQ(train::firstHostOfNodeList("node1"), "node1");
  EXPECT_EQ(train::firstHostOfNodeList("node[07-09,12]"), "node07");
  EXPECT_EQ(train::firstHostOfNodeList("gpu[3,5]-ib,cpu1"), "gpu3-ib");
  EXPECT_EQ(train::firstHostOfNodeList("a,b[1-2]"), "a");
  EXPECT_EQ(train::firstHostOfNodeList("rack[2]node[4-5]"), "rack2node[4-5]");
  EXPECT_THROW(train::firstHostOfNodeList("node[-3]"), DistributedError);
}

/// A free TCP port for a rendezvous (each test its own, so a lingering socket cannot clash).
int freePort()
{
  static int next = 29000 + static_cast<int>(::getpid() % 2000) * 2;
  return next += 2;
}

ProcessGroupConfig loopback(int rank, int world, int port, double timeout_s = 20)
{
  ProcessGroupConfig c;
  c.rank = rank;
  c.world_size = world;
  c.master_addr = "127.0.0.1";
  c.master_port = port;
  c.timeout_s = timeout_s;
  c.source = "torchrun";
  return c;
}

TEST(Distributed, TwoRanksAverageTheirGradientsByTheirShareOfTheBatch)
{
  if (!train::distributedAvailable())
    GTEST_SKIP() << "built without libgloo";
  const int port = freePort();
  // Rank r holds gradients r + 1 (and a parameter with no gradient) for a share of 1 + 2 r samples; rank 1 votes stop.
  auto rankBody = [port](int rank) {
    auto sync = train::GradientSync(train::joinProcessGroup(loopback(rank, 2, port)));
    auto w = torch::full({2, 3}, 10.f * (rank + 1)), unused = torch::zeros({4});
    w.mutable_grad() = torch::full({2, 3}, static_cast<float>(rank + 1));
    std::vector<torch::Tensor> b = {w.clone()};
    sync.broadcast(b);  // rank 0's values everywhere
    sync.voteStop(rank == 1);
    sync.average({w, unused}, 1 + 2 * rank);
    return std::make_tuple(w.grad().clone(), b[0], sync.stopRequested(), unused.grad().defined(), sync.bufferSize());
  };
  auto r1 = std::async(std::launch::async, rankBody, 1);
  const auto [g0, b0, stop0, unused0, size0] = rankBody(0);
  const auto [g1, b1, stop1, unused1, size1] = r1.get();
  const float expect = (1.f * 1 + 2.f * 3) / 4;  // (share-weighted sum) / global batch
  EXPECT_TRUE(torch::allclose(g0, torch::full({2, 3}, expect))) << g0;
  EXPECT_TRUE(torch::equal(g0, g1));
  EXPECT_TRUE(torch::equal(b1, torch::full({2, 3}, 10.f)));
  EXPECT_TRUE(stop0 && stop1) << "one rank's stop vote reaches every rank";
  EXPECT_FALSE(unused0 || unused1) << "an undefined gradient stays undefined";
  EXPECT_EQ(size0, 6 + 4 + 2);
}

TEST(Distributed, ARendezvousWithoutRankZeroFailsWithinItsTimeout)
{
  if (!train::distributedAvailable())
    GTEST_SKIP() << "built without libgloo";
  const int port = freePort();
  const std::string e = test::errorOf<DistributedError>([&] { train::joinProcessGroup(loopback(1, 2, port, 2)); });
  EXPECT_NE(e.find(fmt::format("rendezvous at 127.0.0.1:{} did not complete within 2 s", port)), std::string::npos)
      << e;
}

TEST(Distributed, APeerThatLeavesFailsTheNextCollectiveInsteadOfHanging)
{
  if (!train::distributedAvailable())
    GTEST_SKIP() << "built without libgloo";
  const int port = freePort();
  auto leaver = std::async(std::launch::async, [port] {
    auto g = train::joinProcessGroup(loopback(1, 2, port, 5));
    g->barrier();
  });  // joins, takes part in one collective, and drops its group (closing its sockets)
  auto g = train::joinProcessGroup(loopback(0, 2, port, 5));
  g->barrier();
  leaver.get();
  auto t = torch::ones({8});
  const std::string e = test::errorOf<DistributedError>([&] { g->allreduceSum(t); });
  EXPECT_NE(e.find("rank 0 of 2: the all-reduce failed"), std::string::npos) << e;
  EXPECT_NE(e.find("--resume"), std::string::npos) << e;
}

TEST(Distributed, TheLoadersShardsTogetherAreTheOneProcessBatch)
{
  data::LoaderConfig cfg;
  cfg.batch_size = 6;
  cfg.drop_last = false;
  const int64_t windows = 20;  // 3 whole batches and a last one of 2
  std::vector<uint32_t> order;
  data::epochOrder(cfg, windows, 3, order);
  auto batches = [&](const data::LoaderConfig& c) {
    std::vector<std::vector<int64_t>> out;
    int64_t cursor = 0;
    std::vector<int64_t> ids;
    while (data::nextBatchIds(c, order, windows, cursor, ids))
      out.push_back(ids);
    EXPECT_EQ(static_cast<int64_t>(out.size()), data::batchesPerEpoch(c, windows));
    return out;
  };
  const auto whole = batches(cfg);
  ASSERT_EQ(whole.size(), 4u);
  for (int world : {2, 3})
  {
    std::vector<std::vector<std::vector<int64_t>>> shards;
    for (int r = 0; r < world; ++r)
    {
      auto c = cfg;
      c.shard_index = r;
      c.shard_count = world;
      shards.push_back(batches(c));
    }
    // The last batch of 2 windows is trained by 2 shards, and dropped by 3 (one shard would have none).
    const size_t n = world == 2 ? 4 : 3;
    ASSERT_EQ(shards[0].size(), n) << world;
    for (size_t b = 0; b < n; ++b)
    {
      std::vector<int64_t> joined;
      for (int r = 0; r < world; ++r)
        joined.insert(joined.end(), shards[r][b].begin(), shards[r][b].end());
      EXPECT_EQ(joined, whole[b]) << "world " << world << " batch " << b;
    }
  }
}

/// Frames of a toy dataset: row r's observation is r itself.
class RowFrames : public train::FrameSource
{
public:
  explicit RowFrames(std::vector<int64_t> starts) : starts_(std::move(starts)) {}
  const std::vector<int64_t>& trajectoryStarts() const override { return starts_; }
  void frames(const std::vector<int64_t>& rows, const torch::Device&, bool, torch::Tensor& obs,
              torch::Tensor& proprio) override
  {
    obs = torch::Tensor();
    proprio = torch::tensor(rows).to(torch::kFloat).unsqueeze(1);
  }
  torch::Tensor actions(const std::vector<int64_t>& rows) const override
  {
    return torch::tensor(rows).to(torch::kFloat).unsqueeze(1).repeat({1, 2});
  }
  int channels() const override { return 0; }
  int imageSize() const override { return 0; }
  int proprioDim() const override { return 1; }
  int actionDim() const override { return 2; }

private:
  std::vector<int64_t> starts_;
};

TEST(Distributed, AGoalConditionedBatchsShardsTogetherAreTheOneProcessBatch)
{
  RowFrames frames({0, 40, 90, 200});
  methods::GoalSampler sampler(frames.trajectoryStarts());
  methods::GoalMix mix;
  mix.p_curgoal = 0.2;
  mix.p_trajgoal = 0.5;
  mix.p_randomgoal = 0.3;
  mix.geom_sample = true;
  auto make = [&](int shard, int shards) {
    return methods::GcBatch(sampler, frames, 77, 12, torch::ones({2}), torch::kCPU, false, shard, shards);
  };
  auto whole = make(0, 1);
  const auto goals = whole.goals(mix, 0.99);
  std::vector<int64_t> states, next, joined_goals;
  std::vector<torch::Tensor> actions;
  for (int r = 0; r < 3; ++r)
  {
    auto b = make(r, 3);
    EXPECT_EQ(b.size(), 4);
    const auto g = b.goals(mix, 0.99);
    states.insert(states.end(), b.states().begin(), b.states().end());
    const auto n = b.next();
    next.insert(next.end(), n.begin(), n.end());
    joined_goals.insert(joined_goals.end(), g.begin(), g.end());
    actions.push_back(b.actions());
  }
  EXPECT_EQ(states, whole.states());
  EXPECT_EQ(next, whole.next());
  EXPECT_EQ(joined_goals, goals);
  EXPECT_TRUE(torch::equal(torch::cat(actions), whole.actions()));
  EXPECT_THROW(make(0, 5), std::invalid_argument);  // 12 samples do not split 5 ways
}

// ---------------------------------------------------------------------------------------------------------------
// pldm_train as processes.

/// Every tensor of a checkpoint's part `part` ("model" for PLDM, "networks" for a baseline), by its dotted name.
void readTensors(torch::serialize::InputArchive& ar, const std::string& prefix, std::map<std::string, torch::Tensor>& out)
{
  for (const auto& key : ar.keys())
  {
    torch::Tensor t;
    if (ar.try_read(key, t))
    {
      out[prefix + key] = t;
      continue;
    }
    torch::serialize::InputArchive sub;
    if (ar.try_read(key, sub))
      readTensors(sub, prefix + key + ".", out);
  }
}

std::map<std::string, torch::Tensor> weights(const std::string& checkpoint, const std::string& part)
{
  torch::serialize::InputArchive ar, sub;
  ar.load_from(checkpoint);
  EXPECT_TRUE(ar.try_read(part, sub)) << checkpoint << " has no part " << part;
  std::map<std::string, torch::Tensor> out;
  readTensors(sub, "", out);
  EXPECT_FALSE(out.empty());
  return out;
}

/// The largest absolute difference between two checkpoints' weights.
double maxDifference(const std::string& a, const std::string& b, const std::string& part)
{
  const auto wa = weights(a, part), wb = weights(b, part);
  EXPECT_EQ(wa.size(), wb.size());
  double d = 0;
  for (const auto& [name, t] : wa)
  {
    if (!wb.count(name))
    {
      ADD_FAILURE() << name << " missing from " << b;
      continue;
    }
    d = std::max(d, (t - wb.at(name)).abs().max().item<double>());
  }
  return d;
}

/// `pldm_train` of `config` into `out`; with `world` > 1, that many ranks on the loopback, side by side.
std::string trainCommand(const std::string& config, const std::string& out, int world, int port,
                         const std::string& extra = "", const std::string& env = "")
{
  const std::string train = test::bin("pldm_train") + " --config " + config + " --output " + out + " " + extra;
  if (world == 1)
    return env + " " + train;
  std::string cmd;
  for (int r = world - 1; r >= 0; --r)
    cmd += fmt::format("{} WORLD_SIZE={} RANK={} MASTER_ADDR=127.0.0.1 MASTER_PORT={} {} > {}.rank{}.log 2>&1 {}",
                       env, world, r, port, train, out, r, r > 0 ? "& " : "; s=$?; wait; exit $s");
  return cmd;
}

std::string slurp(const std::string& path)
{
  std::ifstream in(path);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

/// A small training config of `method`, on the tiny test dataset config, with a batch of `batch`.
std::string writeConfig(const test::TempDir& dir, const std::string& name, const std::string& method, int batch,
                        int steps)
{
  const std::string path = dir.file(name + ".yaml");
  std::ofstream out(path);
  out << "name: " << name << "\nenv: two_rooms\nmethod: " << method << "\n"
      << "data: {generate: " << test::source("config/two_rooms/datasets/good_quality.yaml") << ", transitions: 6000}\n"
      << "loader: {window: 8, batch_size: " << batch << ", seed: 0}\n"
      << "optim: {base_lr: 0.003, weight_decay: 0.0, warmup_fraction: 0.0, final_lr_fraction: 1.0, epochs: 1, "
         "extra_epoch: false, max_steps: " << steps << "}\n"
      << "run: {seed: 7, threads: 1, log_every: 5, checkpoint_every: 5, normalizer_frames: 2000}\n";
  if (method == "pldm")
    // The VICReg variance and covariance terms are batch statistics (per rank's share, docs/scale.md); the others
    // are per-sample means, whose gradients the ranks' average reproduces exactly.
    out << "model: {encoder: fast_cnn, predictor: mlp, latent_dim: 16, hidden: 64, fast_channels: 16}\n"
        << "loss: {std: 0.0, cov: 0.0}\nprobe: {enabled: false}\n";
  else
    out << method << ": {encoder: fast_cnn, encoder_dim: 16, fast_channels: 8, hidden: 64, depth: 2}\n";
  return path;
}

class DistributedTraining : public ::testing::TestWithParam<std::string>
{
protected:
  void SetUp() override
  {
    if (!train::distributedAvailable())
      GTEST_SKIP() << "built without libgloo";
  }
  std::string part() const { return GetParam() == "pldm" ? "model" : "networks"; }
};

// Two ranks with half of a global batch of 16 each end where one process with the batch of 16 ends, within float
// rounding; one process with the batch of 8 (what a rank alone sees) ends far from both, so the test can tell.
TEST_P(DistributedTraining, TwoProcessesEndWithTheParametersOfOneWithTheSameGlobalBatch)
{
  test::TempDir dir;
  const std::string cfg16 = writeConfig(dir, "b16", GetParam(), 16, 20), cfg8 = writeConfig(dir, "b8", GetParam(), 8, 20);
  auto r = test::run(trainCommand(cfg16, dir.file("one"), 1, 0));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  r = test::run(trainCommand(cfg16, dir.file("two"), 2, freePort()));
  ASSERT_EQ(r.exit_code, 0) << slurp(dir.file("two.rank0.log")) << slurp(dir.file("two.rank1.log"));
  r = test::run(trainCommand(cfg8, dir.file("half"), 1, 0));
  ASSERT_EQ(r.exit_code, 0) << r.output;

  const double two = maxDifference(dir.file("one/checkpoint.pt"), dir.file("two/checkpoint.pt"), part());
  const double half = maxDifference(dir.file("one/checkpoint.pt"), dir.file("half/checkpoint.pt"), part());
  std::printf("%s: max |one process - two ranks| = %.3g, max |batch 16 - batch 8| = %.3g\n", GetParam().c_str(), two,
              half);
  EXPECT_LT(two, 1e-5) << "2 ranks vs 1 process, batch 16";
  EXPECT_GT(half, 100 * std::max(two, 1e-6)) << "a batch of 8 should end elsewhere (" << half << ")";
  // Rank 0 alone writes the folder, and logs the ranks' mean losses.
  EXPECT_TRUE(std::filesystem::exists(dir.file("two/losses.csv")));
  EXPECT_NE(slurp(dir.file("two.rank0.log")).find("data-parallel: rank 0 of 2"), std::string::npos);
  EXPECT_EQ(slurp(dir.file("two.rank1.log")).find("[pldm_train] step"), std::string::npos);
}

INSTANTIATE_TEST_SUITE_P(Methods, DistributedTraining, ::testing::Values("pldm", "gcbc"));

// SIGKILL one rank mid-run: the other exits non-zero within its timeout, naming the failure, and the run resumes from
// the last checkpoint, both with two ranks and with one.
TEST(DistributedTraining, AKilledRankStopsTheOtherAndTheRunResumesAtAnyWorldSize)
{
  if (!train::distributedAvailable())
    GTEST_SKIP() << "built without libgloo";
  test::TempDir dir;
  const std::string cfg = writeConfig(dir, "run", "pldm", 16, 400);
  const std::string out = dir.file("out"), ckpt = out + "/checkpoint.pt";
  const int port = freePort();
  // Each rank is pldm_train itself (no shell between), its output in out.rank<r>.log.
  auto spawnRank = [&](int rank) {
    const std::string log = out + ".rank" + std::to_string(rank) + ".log", train = test::bin("pldm_train");
    const pid_t pid = fork();
    if (pid == 0)
    {
      setenv("WORLD_SIZE", "2", 1);
      setenv("RANK", std::to_string(rank).c_str(), 1);
      setenv("MASTER_ADDR", "127.0.0.1", 1);
      setenv("MASTER_PORT", std::to_string(port).c_str(), 1);
      setenv("PLDM_DIST_TIMEOUT", "10", 1);
      const int fd = open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      dup2(fd, 1);
      dup2(fd, 2);
      execl(train.c_str(), train.c_str(), "--config", cfg.c_str(), "--output", out.c_str(),
            static_cast<char*>(nullptr));
      _exit(127);
    }
    return pid;
  };
  const pid_t r0 = spawnRank(0), r1 = spawnRank(1);
  // Kill rank 1 once a checkpoint past step 20 exists.
  const auto t0 = std::chrono::steady_clock::now();
  while (!(std::filesystem::exists(ckpt) && train::readCheckpointMeta(ckpt).step >= 20))
  {
    int st = 0;
    ASSERT_NE(waitpid(r0, &st, WNOHANG), r0) << "rank 0 ended early:\n" << slurp(out + ".rank0.log");
    ASSERT_LT(std::chrono::steady_clock::now() - t0, std::chrono::seconds(120)) << slurp(out + ".rank0.log");
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  kill(r1, SIGKILL);
  int st1 = 0, st0 = 0;
  waitpid(r1, &st1, 0);
  const auto t_kill = std::chrono::steady_clock::now();
  waitpid(r0, &st0, 0);
  const double waited = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_kill).count();
  const std::string log0 = slurp(out + ".rank0.log");
  ASSERT_TRUE(WIFEXITED(st0)) << log0;
  EXPECT_NE(WEXITSTATUS(st0), 0) << log0;
  std::printf("rank 0 exited %d, %.2f s after rank 1 was killed\n", WEXITSTATUS(st0), waited);
  EXPECT_LT(waited, 60) << "rank 0 should stop within its 10 s timeout, not hang";
  EXPECT_NE(log0.find("a peer rank died or stalled"), std::string::npos) << log0;
  const int64_t saved = train::readCheckpointMeta(ckpt).step;
  ASSERT_GE(saved, 20);
  ASSERT_LT(saved, 400);

  // Resume with one process, then (from a copy of the same checkpoint) with two: both finish the 400 steps.
  std::filesystem::copy(out, dir.file("out2"), std::filesystem::copy_options::recursive);
  auto r = test::run(test::bin("pldm_train") + " --config " + cfg + " --output " + out + " --resume");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_EQ(train::readCheckpointMeta(ckpt).step, 400);
  r = test::run(trainCommand(cfg, dir.file("out2"), 2, freePort(), "--resume"));
  ASSERT_EQ(r.exit_code, 0) << slurp(dir.file("out2.rank0.log")) << slurp(dir.file("out2.rank1.log"));
  EXPECT_EQ(train::readCheckpointMeta(dir.file("out2/checkpoint.pt")).step, 400);
  EXPECT_NE(slurp(dir.file("out2.rank0.log")).find(fmt::format("resuming {} at step {}", dir.file("out2/checkpoint.pt"),
                                                                saved)),
            std::string::npos);
}

TEST(DistributedTraining, BadRendezvousSettingsGetAClearError)
{
  test::TempDir dir;
  const std::string cfg = writeConfig(dir, "run", "pldm", 16, 10);
  const std::string train = test::bin("pldm_train") + " --config " + cfg + " --output " + dir.file("out");
  auto r = test::run("WORLD_SIZE=2 RANK=0 MASTER_ADDR=127.0.0.1 " + train);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find("WORLD_SIZE=2 is set but MASTER_PORT is not"), std::string::npos) << r.output;
  r = test::run("WORLD_SIZE=2 RANK=0 MASTER_ADDR=127.0.0.1 MASTER_PORT=port " + train);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find("MASTER_PORT=`port` is not an integer"), std::string::npos) << r.output;
  if (!train::distributedAvailable())
    return;
  r = test::run(fmt::format("WORLD_SIZE=2 RANK=1 MASTER_ADDR=127.0.0.1 MASTER_PORT={} PLDM_DIST_TIMEOUT=2 {}",
                            freePort(), train));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find("did not complete within 2 s"), std::string::npos) << r.output;
  // A global batch the ranks cannot share is refused before the rendezvous.
  r = test::run(fmt::format("WORLD_SIZE=3 RANK=0 MASTER_ADDR=127.0.0.1 MASTER_PORT={} PLDM_DIST_TIMEOUT=2 {}",
                            freePort(), train));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find("loader.batch_size = 16 (the global batch) is not divisible by the 3 data-parallel ranks"),
            std::string::npos) << r.output;
}

}  // namespace
}  // namespace pldm
