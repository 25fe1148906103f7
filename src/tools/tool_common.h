#pragma once
// Shared scaffolding of the pldm command-line tools: uniform error reporting and progress lines.

#include "pldm/common/hash.h"

#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <exception>
#include <fstream>
#include <functional>
#include <string>

namespace pldm
{
namespace tools
{
/// Runs `body`, turning every exception into one `error:` line on stderr and exit code 1 (2 for usage errors).
inline int runTool(const std::string& name, CLI::App& app, int argc, char** argv, const std::function<int()>& body)
{
  try
  {
    app.parse(argc, argv);
  }
  catch (const CLI::ParseError& e)
  {
    return app.exit(e);
  }
  try
  {
    return body();
  }
  catch (const std::exception& e)
  {
    std::fprintf(stderr, "%s: error: %s\n", name.c_str(), e.what());
    return 1;
  }
}

using pldm::fileHash;

/// A flag that SIGINT and SIGTERM raise, for tools that save their work and exit cleanly when asked to stop.
inline const std::atomic<bool>* stopOnSignals()
{
  static std::atomic<bool> stop{false};
  auto raise = [](int) { stop = true; };
  std::signal(SIGINT, raise);
  std::signal(SIGTERM, raise);
  return &stop;
}

/// Prints "<name> done/total (pct), rate unit/s, ETA" at most once per `period` seconds, and always at the end.
class ProgressLine
{
public:
  ProgressLine(std::string name, std::string unit, double period_s = 1.0)
    : name_(std::move(name)), unit_(std::move(unit)), period_(period_s), start_(Clock::now()), last_(start_)
  {
  }
  void operator()(int64_t done, int64_t total)
  {
    const auto now = Clock::now();
    if (done < total && std::chrono::duration<double>(now - last_).count() < period_)
      return;
    last_ = now;
    const double el = std::chrono::duration<double>(now - start_).count();
    const double rate = el > 0 ? done / el : 0.0;
    const double eta = rate > 0 ? (total - done) / rate : 0.0;
    std::fprintf(stderr, "[%s] %lld/%lld %s (%.1f%%), %.0f %s/s, elapsed %.1f s, ETA %.1f s\n", name_.c_str(),
                 static_cast<long long>(done), static_cast<long long>(total), unit_.c_str(),
                 total > 0 ? 100.0 * done / total : 100.0, rate, unit_.c_str(), el, eta);
  }

private:
  using Clock = std::chrono::steady_clock;
  std::string name_, unit_;
  double period_;
  Clock::time_point start_, last_;
};

}  // namespace tools
}  // namespace pldm
