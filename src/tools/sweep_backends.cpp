#include "sweep_backends.h"

#include <fmt/format.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <stdexcept>

#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

extern char** environ;

namespace pldm
{
namespace tools
{
namespace fs = std::filesystem;

std::string shellQuote(const std::string& s)
{
  // Words of safe characters stay as they are, so that the job scripts read as typed.
  if (!s.empty() && s.find_first_not_of("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789_./:=@%+-,") ==
                        std::string::npos)
    return s;
  std::string out = "'";
  for (char c : s)
    out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

std::string commandLine(const SweepCommand& cmd, const std::vector<std::string>& extra)
{
  std::string line = shellQuote(cmd.exe);
  for (const auto& a : cmd.args)
    line += " " + shellQuote(a);
  for (const auto& a : extra)
    line += " " + (a.find('$') == 0 ? "\"" + a + "\"" : shellQuote(a));  // "$SLURM_ARRAY_TASK_ID" expands
  return line;
}

std::string arraySpec(std::vector<int64_t> indices)
{
  std::sort(indices.begin(), indices.end());
  std::string spec;
  for (size_t i = 0; i < indices.size();)
  {
    size_t j = i;
    while (j + 1 < indices.size() && indices[j + 1] == indices[j] + 1)
      ++j;
    spec += (spec.empty() ? "" : ",") +
            (j == i ? std::to_string(indices[i]) : fmt::format("{}-{}", indices[i], indices[j]));
    i = j + 1;
  }
  return spec;
}

std::string slurmScript(const SweepCommand& cmd, const SlurmOptions& o, const std::string& job, bool gpus,
                        const std::string& log_pattern, const std::string& what, const std::string& command)
{
  std::string s = "#!/bin/bash\n";
  s += fmt::format("# pldm sweep `{}`: {}\n", cmd.name, what);
  s += "# Written by pldm_experiment --backend slurm; submitting again submits only the runs not yet done.\n";
  s += fmt::format("#SBATCH --job-name=pldm-{}-{}\n", cmd.name, job);
  s += fmt::format("#SBATCH --output={}\n", (fs::path(cmd.output) / "slurm" / "logs" / log_pattern).string());
  s += fmt::format("#SBATCH --ntasks=1\n#SBATCH --cpus-per-task={}\n", o.cpus_per_task);
  if (!o.time.empty())
    s += fmt::format("#SBATCH --time={}\n", o.time);
  if (!o.partition.empty())
    s += fmt::format("#SBATCH --partition={}\n", o.partition);
  if (gpus && o.gpus > 0)
    s += fmt::format("#SBATCH --gpus={}\n", o.gpus);
  return s + "set -euo pipefail\n" + command + "\n";
}

namespace
{
/// `sbatch --parsable <args>`'s job id; throws with sbatch's words if it fails.
std::string sbatch(const std::string& args)
{
  const std::string line = "sbatch --parsable " + args + " 2>&1";
  FILE* p = popen(line.c_str(), "r");
  if (!p)
    throw std::runtime_error("could not run sbatch (is Slurm installed and on PATH?)");
  std::string out;
  char buf[256];
  while (fgets(buf, sizeof buf, p))
    out += buf;
  const int status = pclose(p);
  while (!out.empty() && (out.back() == '\n' || out.back() == '\r'))
    out.pop_back();
  const std::string id = out.substr(0, out.find(';'));  // "<job id>[;<cluster>]"
  if (status != 0 || id.empty() || id.find_first_not_of("0123456789") != std::string::npos)
    throw std::runtime_error(fmt::format("`{}` failed: {}", line, out));
  return id;
}

void writeScript(const fs::path& path, const std::string& text)
{
  std::ofstream(path) << text;
  fs::permissions(path, fs::perms::owner_exec | fs::perms::group_exec, fs::perm_options::add);
}
}  // namespace

int submitSlurm(const SweepCommand& cmd, const std::vector<int64_t>& pending, const SlurmOptions& o, bool dry_run)
{
  const fs::path dir = fs::path(cmd.output) / "slurm";
  fs::create_directories(dir / "logs");
  const std::string threads = std::to_string(o.cpus_per_task);
  const fs::path datasets = dir / "datasets.sbatch", array = dir / "array.sbatch", collect = dir / "collect.sbatch";
  writeScript(datasets, slurmScript(cmd, o, "datasets", false, "datasets_%j.out",
                                    "generates each point's dataset once, before the runs that train on it",
                                    "exec " + commandLine(cmd, {"--datasets-only"})));
  writeScript(array, slurmScript(cmd, o, "runs", true, "run_%a_%A.out",
                                 "array task i trains and evaluates run i of the sweep (the run numbers are "
                                 "`pldm_experiment --collect`'s listing)",
                                 "exec " + commandLine(cmd, {"--threads", threads, "--run-index",
                                                             "$SLURM_ARRAY_TASK_ID"})));
  writeScript(collect, slurmScript(cmd, o, "collect", false, "collect_%j.out",
                                   "gathers every run's eval.json into results.json, results.md and the plot, and "
                                   "lists the runs that did not finish",
                                   "exec " + commandLine(cmd, {"--collect"})));
  const std::string spec = arraySpec(pending);
  const std::string d_cmd = shellQuote(datasets.string());
  const auto a_cmd = [&](const std::string& after) {
    return fmt::format("--dependency=afterok:{} --array={} {}", after, spec, shellQuote(array.string()));
  };
  const auto c_cmd = [&](const std::string& after) {
    return fmt::format("--dependency=afterany:{} {}", after, shellQuote(collect.string()));
  };
  if (dry_run)
  {
    for (const auto& f : {datasets, array, collect})
    {
      std::ifstream in(f);
      std::printf("==> %s <==\n%s\n", f.string().c_str(),
                  std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()).c_str());
    }
    std::printf("sbatch --parsable %s\nsbatch --parsable %s\nsbatch --parsable %s\n", d_cmd.c_str(),
                a_cmd("<datasets job>").c_str(), c_cmd("<array job>").c_str());
    std::fprintf(stderr, "[pldm_experiment] dry run: %zu runs would be submitted (array %s); nothing submitted\n",
                 pending.size(), spec.c_str());
    return 0;
  }
  const std::string d = sbatch(d_cmd);
  const std::string a = sbatch(a_cmd(d));
  const std::string c = sbatch(c_cmd(a));
  std::fprintf(stderr,
               "[pldm_experiment] submitted %zu runs: datasets job %s, array job %s (tasks %s), collect job %s; "
               "logs in %s\n",
               pending.size(), d.c_str(), a.c_str(), spec.c_str(), c.c_str(), (dir / "logs").string().c_str());
  std::printf("{\"datasets_job\": %s, \"array_job\": %s, \"collect_job\": %s, \"runs\": %zu}\n", d.c_str(), a.c_str(),
              c.c_str(), pending.size());
  return 0;
}

int runLocalJobs(const SweepCommand& cmd, int jobs)
{
  const fs::path logs = fs::path(cmd.output) / "logs";
  fs::create_directories(logs);
  const auto log_of = [&](int k) { return (logs / fmt::format("shard_{}_of_{}.log", k, jobs)).string(); };
  std::vector<pid_t> pids;
  for (int k = 0; k < jobs; ++k)
  {
    std::vector<std::string> args = {cmd.exe};
    args.insert(args.end(), cmd.args.begin(), cmd.args.end());
    args.insert(args.end(), {"--shard", fmt::format("{}/{}", k, jobs), "--no-plot"});
    std::vector<char*> argv;
    for (auto& a : args)
      argv.push_back(a.data());
    argv.push_back(nullptr);
    const std::string log = log_of(k);
    posix_spawn_file_actions_t fa;
    posix_spawn_file_actions_init(&fa);
    posix_spawn_file_actions_addopen(&fa, STDOUT_FILENO, log.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0644);
    posix_spawn_file_actions_adddup2(&fa, STDOUT_FILENO, STDERR_FILENO);
    pid_t pid = 0;
    const int err = posix_spawn(&pid, cmd.exe.c_str(), &fa, nullptr, argv.data(), environ);
    posix_spawn_file_actions_destroy(&fa);
    if (err != 0)
      throw std::runtime_error(fmt::format("could not start shard {}/{}: {}", k, jobs, std::strerror(err)));
    std::fprintf(stderr, "[pldm_experiment] shard %d/%d started (pid %d), log %s\n", k, jobs, static_cast<int>(pid),
                 log.c_str());
    pids.push_back(pid);
  }
  int rc = 0;
  for (size_t k = 0; k < pids.size(); ++k)
  {
    int status = 0;
    while (waitpid(pids[k], &status, 0) < 0 && errno == EINTR)
    {
    }
    const int code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
    if (code != 0)
    {
      std::fprintf(stderr, "[pldm_experiment] shard %zu/%d exited with %d; see %s\n", k, jobs, code,
                   log_of(static_cast<int>(k)).c_str());
      rc = rc == 0 ? code : rc;
    }
  }
  return rc;
}

}  // namespace tools
}  // namespace pldm
