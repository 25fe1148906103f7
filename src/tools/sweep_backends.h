#pragma once
// pldm_experiment's backends: where a sweep's runs execute. Both run the same command as a plain invocation, so a
// run on a cluster is the run a laptop makes:
// - local --jobs N: N shard processes of this executable side by side (`--shard k/N`), then one collection;
// - slurm: one `sbatch --array` job, a task per run (`--run-index $SLURM_ARRAY_TASK_ID`), after a job that
//   generates the points' datasets and before one that collects the results (docs/scale.md).

#include <cstdint>
#include <string>
#include <vector>

namespace pldm
{
namespace tools
{
/// How the sweep's processes are started: this executable with the options every run of the sweep shares.
struct SweepCommand
{
  std::string exe;                ///< absolute path of pldm_experiment
  std::vector<std::string> args;  ///< the experiment file and the shared options (--output, --threads, ...)
  std::string output;             ///< the sweep's output folder (absolute)
  std::string name;               ///< the experiment's name
};

/// `s` quoted for a POSIX shell (as it is where it has no character a shell would read).
std::string shellQuote(const std::string& s);

/// The command line of `cmd` with `extra` options after the shared ones, quoted for a shell.
std::string commandLine(const SweepCommand& cmd, const std::vector<std::string>& extra);

/// Sorted run numbers as a Slurm array spec: "0-3,5,7-9".
std::string arraySpec(std::vector<int64_t> indices);

/// Resources of every Slurm job of the sweep (`sbatch` options; empty / 0 leaves the cluster's default).
struct SlurmOptions
{
  std::string partition, time;
  int cpus_per_task = 1;
  int gpus = 0;  ///< per array task only (the dataset and collection jobs need none)
};

/// One job script: `#SBATCH` lines from `o`, its log file pattern, a comment saying what it does, the command.
std::string slurmScript(const SweepCommand& cmd, const SlurmOptions& o, const std::string& job, bool gpus,
                        const std::string& log_pattern, const std::string& what, const std::string& command);

/// Writes <output>/slurm/{datasets,array,collect}.sbatch for the runs `pending` and submits them chained with
/// `sbatch --parsable` (datasets; the array after it succeeds; the collection after the array ends, however it
/// ends). `dry_run`: prints the scripts and the sbatch commands instead. Returns the tool's exit code.
int submitSlurm(const SweepCommand& cmd, const std::vector<int64_t>& pending, const SlurmOptions& o, bool dry_run);

/// Runs shards 0..jobs-1 of the sweep as child processes of `cmd` (each logging to <output>/logs/shard_k_of_N.log)
/// and waits for all of them. Returns 0 if every shard exited 0, else the first non-zero status.
int runLocalJobs(const SweepCommand& cmd, int jobs);

}  // namespace tools
}  // namespace pldm
