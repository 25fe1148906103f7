#pragma once
// Helpers shared by the tests: temporary directories, running the project's own executables, error messages.

#include <array>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <functional>
#include <stdexcept>
#include <string>

namespace pldm
{
namespace test
{
/// A fresh directory removed at scope exit.
class TempDir
{
public:
  TempDir()
  {
    char tmpl[] = "/tmp/pldm_test_XXXXXX";
    path_ = ::mkdtemp(tmpl);
  }
  ~TempDir() { std::filesystem::remove_all(path_); }
  std::string file(const std::string& name) const { return (path_ / name).string(); }

private:
  std::filesystem::path path_;
};

/// Result of running a shell command.
struct CommandResult
{
  int exit_code = -1;
  std::string output;  // stdout and stderr together
};

inline CommandResult run(const std::string& cmd)
{
  CommandResult r;
  FILE* p = ::popen((cmd + " 2>&1").c_str(), "r");
  if (!p)
    return r;
  std::array<char, 4096> buf;
  size_t n;
  while ((n = std::fread(buf.data(), 1, buf.size(), p)) > 0)
    r.output.append(buf.data(), n);
  const int status = ::pclose(p);
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

inline std::string bin(const std::string& tool)
{
  return std::string(PLDM_BIN_DIR) + "/" + tool;
}

inline std::string source(const std::string& rel)
{
  return std::string(PLDM_SOURCE_DIR) + "/" + rel;
}

/// The message of the E that `f` throws, or "" if it throws nothing (an exception of another type propagates).
template <typename E = std::exception>
std::string errorOf(const std::function<void()>& f)
{
  try
  {
    f();
  }
  catch (const E& e)
  {
    return e.what();
  }
  return "";
}

}  // namespace test
}  // namespace pldm
