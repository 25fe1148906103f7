#include "pldm/train/distributed.h"

#include <fmt/format.h>

#include <cerrno>
#include <chrono>
#include <cstdlib>
#include <limits>

#ifdef PLDM_HAVE_GLOO
#include <torch/csrc/distributed/c10d/ProcessGroupGloo.hpp>
#include <torch/csrc/distributed/c10d/TCPStore.hpp>
#endif

namespace pldm
{
namespace train
{
namespace
{
using Clock = std::chrono::steady_clock;

/// An integer variable, or `fallback` when unset; a value that is not an integer in [lo, hi] names itself.
int64_t intVar(const ProcessGroupConfig::Getenv& env, const char* name, int64_t fallback, int64_t lo, int64_t hi)
{
  const char* v = env(name);
  if (!v || !*v)
    return fallback;
  char* end = nullptr;
  errno = 0;
  const long long x = std::strtoll(v, &end, 10);
  if (errno != 0 || *end != '\0' || x < lo || x > hi)
    throw DistributedError(fmt::format("{}=`{}` is not an integer in [{}, {}]", name, v, lo, hi));
  return x;
}

std::string stringVar(const ProcessGroupConfig::Getenv& env, const char* name)
{
  const char* v = env(name);
  return v ? std::string(v) : std::string();
}

/// A launcher's world size from `world_var` (1 when unset).
ProcessGroupConfig launcher(const ProcessGroupConfig::Getenv& env, const char* source, const char* world_var)
{
  ProcessGroupConfig c;
  c.source = source;
  c.world_size = static_cast<int>(intVar(env, world_var, 1, 1, 65536));
  return c;
}

/// This process's rank, in [0, world size), and its rank on its node.
void readRanks(const ProcessGroupConfig::Getenv& env, const char* rank_var, const char* local_var,
               ProcessGroupConfig& c)
{
  c.rank = static_cast<int>(intVar(env, rank_var, 0, 0, c.world_size - 1));
  c.local_rank = static_cast<int>(intVar(env, local_var, 0, 0, 65535));
}

/// torchrun's variables: all of WORLD_SIZE, RANK, MASTER_ADDR and MASTER_PORT, LOCAL_RANK optional.
ProcessGroupConfig fromTorchrun(const ProcessGroupConfig::Getenv& env)
{
  ProcessGroupConfig c = launcher(env, "torchrun", "WORLD_SIZE");
  if (c.world_size == 1)
    return c;
  for (const char* name : {"RANK", "MASTER_ADDR", "MASTER_PORT"})
    if (stringVar(env, name).empty())
      throw DistributedError(fmt::format("WORLD_SIZE={} is set but {} is not: a data-parallel run needs WORLD_SIZE, "
                                         "RANK, MASTER_ADDR and MASTER_PORT (as torchrun sets them)",
                                         c.world_size, name));
  readRanks(env, "RANK", "LOCAL_RANK", c);
  c.master_addr = stringVar(env, "MASTER_ADDR");
  c.master_port = static_cast<int>(intVar(env, "MASTER_PORT", 0, 1, 65535));
  return c;
}

/// srun's variables. SLURM_STEP_NUM_TASKS exists only inside a job step, so a batch script's own shell (which has
/// SLURM_NTASKS but runs one process) stays a single process.
ProcessGroupConfig fromSlurm(const ProcessGroupConfig::Getenv& env)
{
  ProcessGroupConfig c = launcher(env, "slurm", "SLURM_STEP_NUM_TASKS");
  if (c.world_size == 1)
    return c;
  if (stringVar(env, "SLURM_PROCID").empty())
    throw DistributedError(fmt::format("SLURM_STEP_NUM_TASKS={} is set but SLURM_PROCID is not", c.world_size));
  readRanks(env, "SLURM_PROCID", "SLURM_LOCALID", c);
  c.master_addr = stringVar(env, "MASTER_ADDR");
  if (c.master_addr.empty())
  {
    std::string nodes = stringVar(env, "SLURM_STEP_NODELIST");
    if (nodes.empty())
      nodes = stringVar(env, "SLURM_JOB_NODELIST");
    if (nodes.empty())
      throw DistributedError("a Slurm step of several tasks, but neither MASTER_ADDR nor SLURM_STEP_NODELIST is set");
    c.master_addr = firstHostOfNodeList(nodes);
  }
  // Every task of the step derives the same port from the job and step ids (unless MASTER_PORT says otherwise), so
  // two steps of one job, or two jobs on one node, do not collide.
  const int64_t job = intVar(env, "SLURM_JOB_ID", 0, 0, std::numeric_limits<int64_t>::max());
  const int64_t step = intVar(env, "SLURM_STEP_ID", 0, 0, std::numeric_limits<int64_t>::max());
  c.master_port = static_cast<int>(intVar(env, "MASTER_PORT", 20000 + (job * 7 + step) % 20000, 1, 65535));
  return c;
}
}  // namespace

std::string ProcessGroupConfig::describe() const
{
  if (!distributed())
    return "single process";
  return fmt::format("rank {} of {} (local rank {}, {} variables), rendezvous {}:{}, timeout {} s", rank, world_size,
                     local_rank, source, master_addr, master_port, timeout_s);
}

ProcessGroupConfig ProcessGroupConfig::fromEnvironment(const Getenv& getenv)
{
  const Getenv env = getenv ? getenv : Getenv([](const char* n) { return std::getenv(n); });
  ProcessGroupConfig c = !stringVar(env, "WORLD_SIZE").empty() ? fromTorchrun(env) : fromSlurm(env);
  if (!c.distributed())
    return ProcessGroupConfig();
  c.timeout_s = static_cast<double>(intVar(env, "PLDM_DIST_TIMEOUT", 300, 1, 86400));
  return c;
}

std::string firstHostOfNodeList(const std::string& nodelist)
{
  // The first entry ends at the first comma outside brackets.
  size_t end = 0;
  int depth = 0;
  for (; end < nodelist.size(); ++end)
  {
    const char ch = nodelist[end];
    depth += ch == '[' ? 1 : ch == ']' ? -1 : 0;
    if (ch == ',' && depth == 0)
      break;
  }
  const std::string first = nodelist.substr(0, end);
  const auto open = first.find('[');
  if (open == std::string::npos)
    return first;
  // "prefix[07-09,12]suffix": the first number of the range keeps its zero padding.
  const auto close = first.find(']', open);
  const std::string inside = first.substr(open + 1, close == std::string::npos ? std::string::npos : close - open - 1);
  const std::string start = inside.substr(0, inside.find_first_of("-,"));
  if (start.empty() || close == std::string::npos)
    throw DistributedError(fmt::format("cannot read the first host of the Slurm node list `{}`", nodelist));
  return first.substr(0, open) + start + first.substr(close + 1);
}

void Collective::barrier()
{
  auto t = torch::zeros({1});
  allreduceSum(t);
}

#ifdef PLDM_HAVE_GLOO
namespace
{
bool loopback(const std::string& host)
{
  return host == "localhost" || host.rfind("127.", 0) == 0 || host == "::1";
}

class GlooCollective : public Collective
{
public:
  explicit GlooCollective(const ProcessGroupConfig& cfg) : cfg_(cfg)
  {
    const auto timeout = std::chrono::milliseconds(static_cast<int64_t>(cfg.timeout_s * 1000));
    try
    {
      c10d::TCPStoreOptions so;
      so.port = static_cast<uint16_t>(cfg.master_port);
      so.isServer = cfg.rank == 0;
      so.numWorkers = cfg.world_size;
      so.waitWorkers = true;
      so.timeout = timeout;
      store_ = c10::make_intrusive<c10d::TCPStore>(cfg.master_addr, so);
      auto opts = c10d::ProcessGroupGloo::Options::create();
      opts->devices.push_back(device(cfg));
      opts->timeout = timeout;
      pg_ = c10::make_intrusive<c10d::ProcessGroupGloo>(store_, cfg.rank, cfg.world_size, opts);
    }
    catch (const std::exception& e)
    {
      throw DistributedError(fmt::format(
          "rank {} of {}: the rendezvous at {}:{} did not complete within {} s: {} (check MASTER_ADDR and "
          "MASTER_PORT, that rank 0 runs and every rank was started, and that the port is free)",
          cfg.rank, cfg.world_size, cfg.master_addr, cfg.master_port, cfg.timeout_s, firstLine(e.what())));
    }
  }

  int rank() const override { return cfg_.rank; }
  int worldSize() const override { return cfg_.world_size; }

  void allreduceSum(torch::Tensor& t) override
  {
    std::vector<at::Tensor> v{t};
    run("all-reduce", [&] { return pg_->allreduce(v); });
  }

  void broadcast(std::vector<torch::Tensor>& tensors) override
  {
    for (auto& t : tensors)
    {
      std::vector<at::Tensor> v{t};
      run("broadcast", [&] { return pg_->broadcast(v); });
    }
  }

  void markDone(const std::string& key) override
  {
    try
    {
      store_->set(key, std::vector<uint8_t>{1});
    }
    catch (const std::exception& e)
    {
      throw DistributedError(fmt::format("rank {}: cannot reach the rendezvous store: {}", cfg_.rank,
                                         firstLine(e.what())));
    }
  }

  void waitDone(const std::string& key, double timeout_s) override
  {
    try
    {
      store_->wait({key}, std::chrono::milliseconds(static_cast<int64_t>(timeout_s * 1000)));
    }
    catch (const std::exception& e)
    {
      throw DistributedError(fmt::format("rank {} of {}: waited {} s for `{}` from rank 0: {} (rank 0 failed or is "
                                         "slower than that)", cfg_.rank, cfg_.world_size, timeout_s, key,
                                         firstLine(e.what())));
    }
  }

private:
  /// GLOO_SOCKET_IFNAME names the interface, as in PyTorch; on one host the loopback; else the host's own address.
  static std::shared_ptr<gloo::transport::Device> device(const ProcessGroupConfig& cfg)
  {
    if (const char* ifname = std::getenv("GLOO_SOCKET_IFNAME"); ifname && *ifname)
      return c10d::ProcessGroupGloo::createDeviceForInterface(ifname);
    if (loopback(cfg.master_addr))
      return c10d::ProcessGroupGloo::createDeviceForHostname("127.0.0.1");
    return c10d::ProcessGroupGloo::createDefaultDevice();
  }

  static std::string firstLine(const std::string& s) { return s.substr(0, s.find('\n')); }

  template <typename F>
  void run(const char* what, F&& start)
  {
    try
    {
      start()->wait();
    }
    catch (const std::exception& e)
    {
      throw DistributedError(fmt::format("rank {} of {}: the {} failed: {} (a peer rank died or stalled for more than "
                                         "{} s; resume from the last checkpoint with --resume)",
                                         cfg_.rank, cfg_.world_size, what, firstLine(e.what()), cfg_.timeout_s));
    }
  }

  ProcessGroupConfig cfg_;
  c10::intrusive_ptr<c10d::TCPStore> store_;
  c10::intrusive_ptr<c10d::ProcessGroupGloo> pg_;
};
}  // namespace

bool distributedAvailable()
{
  return true;
}

std::shared_ptr<Collective> joinProcessGroup(const ProcessGroupConfig& cfg)
{
  return std::make_shared<GlooCollective>(cfg);
}
#else
bool distributedAvailable()
{
  return false;
}

std::shared_ptr<Collective> joinProcessGroup(const ProcessGroupConfig& cfg)
{
  throw DistributedError(fmt::format("{}: this build has no data-parallel training (libgloo-dev was not found when "
                                     "pldm was built; install it with scripts/install_deps.sh and rebuild)",
                                     cfg.describe()));
}
#endif

// ---------------------------------------------------------------------------------------------------------------
GradientSync::GradientSync(std::shared_ptr<Collective> group) : group_(std::move(group)) {}

void GradientSync::broadcast(std::vector<torch::Tensor> tensors)
{
  torch::NoGradGuard ng;
  for (auto& t : tensors)
  {
    // Gloo wants contiguous tensors; a channels-last weight is broadcast through a contiguous copy.
    auto c = t.contiguous();
    std::vector<torch::Tensor> one{c};
    group_->broadcast(one);
    if (!c.is_same(t))
      t.copy_(c);
  }
}

void GradientSync::average(const std::vector<torch::Tensor>& params, int64_t samples)
{
  torch::NoGradGuard ng;
  int64_t total = 0;
  for (const auto& p : params)
  {
    if (p.scalar_type() != torch::kFloat)
      throw std::logic_error("GradientSync: every parameter must be float32");
    total += p.numel();
  }
  if (!flat_.defined() || flat_.numel() != total + 2)
    flat_ = torch::zeros({total + 2});
  // Pack: each gradient (zero where undefined) scaled by this rank's share, then the share and the stop vote.
  int64_t off = 0;
  for (const auto& p : params)
  {
    auto slot = flat_.narrow(0, off, p.numel());
    if (p.grad().defined())
      slot.copy_(p.grad().reshape({-1}));
    else
      slot.zero_();
    off += p.numel();
  }
  flat_.narrow(0, 0, total).mul_(static_cast<double>(samples));
  flat_[total] = static_cast<float>(samples);
  flat_[total + 1] = local_stop_ ? 1.f : 0.f;
  const auto t0 = Clock::now();
  group_->allreduceSum(flat_);
  allreduce_s_ += std::chrono::duration<double>(Clock::now() - t0).count();
  ++calls_;
  // Unpack: the weighted sum over the ranks divided by the global batch.
  const double weight = flat_[total].item<double>();
  any_stop_ = flat_[total + 1].item<float>() > 0.f;
  flat_.narrow(0, 0, total).div_(weight);
  // A gradient the graph left undefined stays undefined (the optimiser skips it, as it would in one process); which
  // ones are undefined is a property of the method's graph, the same on every rank.
  off = 0;
  for (const auto& p : params)
  {
    auto& g = const_cast<torch::Tensor&>(p).mutable_grad();
    if (g.defined())
      g.copy_(flat_.narrow(0, off, p.numel()).view(p.sizes()));
    off += p.numel();
  }
}

}  // namespace train
}  // namespace pldm
