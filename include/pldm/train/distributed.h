#pragma once
/// @file distributed.h
/// Data-parallel training over libtorch's c10d (the Gloo backend, rendezvous through a TCPStore): which process is
/// which rank (torchrun's variables or Slurm's), joining the group, and the one flattened all-reduce per step that
/// averages every rank's gradients. docs/scale.md describes the design; the trainer (trainer.h) uses it when the
/// environment says the process is one of several.

#include <torch/torch.h>

#include <functional>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

namespace pldm
{
namespace train
{
/// A rendezvous, a peer or a collective failed (a bad setting, an unreachable master, a rank that died or hung).
class DistributedError : public std::runtime_error
{
public:
  using std::runtime_error::runtime_error;
};

/// Where this process stands in a data-parallel run.
struct ProcessGroupConfig
{
  int rank = 0, world_size = 1, local_rank = 0;
  std::string master_addr;  ///< rank 0's host; rank 0 serves the rendezvous store there
  int master_port = 0;
  double timeout_s = 300;   ///< rendezvous and per-collective timeout (PLDM_DIST_TIMEOUT)
  std::string source = "single";  ///< "single", "torchrun" (WORLD_SIZE, RANK, ...) or "slurm" (srun's variables)

  bool distributed() const { return world_size > 1; }
  std::string describe() const;

  using Getenv = std::function<const char*(const char*)>;
  /// Reads the launcher's variables. torchrun's (WORLD_SIZE, RANK, LOCAL_RANK, MASTER_ADDR, MASTER_PORT) win; else
  /// inside an `srun` step, Slurm's (SLURM_STEP_NUM_TASKS, SLURM_PROCID, SLURM_LOCALID, the first host of
  /// SLURM_STEP_NODELIST; MASTER_ADDR and MASTER_PORT may override, the port defaults to one derived from the job
  /// id); else a single process. Throws DistributedError naming the variable that is missing or bad.
  static ProcessGroupConfig fromEnvironment(const Getenv& getenv = nullptr);
};

/// The first host of a Slurm host list: "node[07-09,12],gpu3" gives "node07".
std::string firstHostOfNodeList(const std::string& nodelist);

/// The collectives a data-parallel trainer needs. One implementation runs on c10d's ProcessGroupGloo; tests may fake
/// it. Every call is collective: each rank makes the same calls in the same order.
class Collective
{
public:
  virtual ~Collective() = default;
  virtual int rank() const = 0;
  virtual int worldSize() const = 0;
  /// Sums `t` (a contiguous CPU tensor) over the ranks, in place.
  virtual void allreduceSum(torch::Tensor& t) = 0;
  /// Overwrites every rank's `tensors` with rank 0's.
  virtual void broadcast(std::vector<torch::Tensor>& tensors) = 0;
  /// Returns when every rank has called it.
  void barrier();
  /// Marks `key` done (one rank calls it), for waitDone() on the others: one rank does a long piece of work, such as
  /// generating the dataset, while the others wait up to `timeout_s`, longer than a collective's timeout.
  virtual void markDone(const std::string& key) = 0;
  virtual void waitDone(const std::string& key, double timeout_s) = 0;
};

/// Joins the process group `cfg` describes: rank 0 serves a TCPStore at master_addr:master_port, the others connect
/// to it, then Gloo connects every pair. Throws DistributedError (naming the address and the timeout) if the
/// rendezvous does not complete, or if this libtorch was built without Gloo.
std::shared_ptr<Collective> joinProcessGroup(const ProcessGroupConfig& cfg);

/// Whether this build can join a process group (libtorch's Gloo backend and libgloo were found at build time).
bool distributedAvailable();

/// Averages a learner's gradients over the ranks, once per optimisation step, in one all-reduce of one flat buffer.
/// A rank's gradients are weighted by its share of the global batch, so an uneven last batch still gives the global
/// batch's mean gradient. The buffer also carries a stop vote, so that an interrupt on any rank stops every rank at
/// the same step.
class GradientSync
{
public:
  explicit GradientSync(std::shared_ptr<Collective> group);

  Collective& group() { return *group_; }
  /// Hands rank 0's values of `tensors` (parameters and buffers) to every rank; a learner calls it once, when
  /// attached, so that every replica starts equal.
  void broadcast(std::vector<torch::Tensor> tensors);
  /// Replaces each parameter's gradient by the ranks' mean, weighted by `samples` (this rank's batch share). A
  /// gradient the graph left undefined stays so. Called between backward and the optimiser step.
  void average(const std::vector<torch::Tensor>& params, int64_t samples);
  /// This rank's stop vote, sent with the next average().
  void voteStop(bool stop) { local_stop_ = stop; }
  /// Whether any rank voted to stop in the last average().
  bool stopRequested() const { return any_stop_; }
  /// Steps averaged so far (one per optimisation step), and the time spent in the all-reduce.
  int64_t calls() const { return calls_; }
  double allreduceSeconds() const { return allreduce_s_; }
  /// Values floated per step (gradients plus the vote and the weight).
  int64_t bufferSize() const { return flat_.defined() ? flat_.numel() : 0; }

private:
  std::shared_ptr<Collective> group_;
  torch::Tensor flat_;  // grown once to the gradients' total size + 2
  bool local_stop_ = false, any_stop_ = false;
  int64_t calls_ = 0;
  double allreduce_s_ = 0.0;
};

}  // namespace train
}  // namespace pldm
