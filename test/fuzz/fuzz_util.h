#pragma once
/// @file fuzz_util.h
/// Shared bits of the libFuzzer harnesses (test/fuzz/README.md). The rule every harness follows: a loader either
/// accepts an input or refuses it with the project's own error type for that loader (pldm/common/error.h). Only
/// that type is caught; anything else (std::out_of_range from a stray substr, c10::Error, a YAML exception, ...)
/// escapes, and libFuzzer reports it as a crash, because a caller that catches the documented type would not
/// catch it either.

#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>

/// Aborts (a libFuzzer crash) with the failed condition when an invariant of an accepted input does not hold.
#define PLDM_FUZZ_EXPECT(cond)                                                                                  \
  do                                                                                                            \
  {                                                                                                             \
    if (!(cond))                                                                                                \
    {                                                                                                           \
      std::fprintf(stderr, "%s:%d: PLDM_FUZZ_EXPECT(%s) failed\n", __FILE__, __LINE__, #cond);                  \
      std::abort();                                                                                             \
    }                                                                                                           \
  } while (0)

namespace pldm_fuzz
{
/// A directory of this process alone (/tmp/pldm_fuzz_<pid>), so that parallel fuzz jobs (-jobs=N) never read each
/// other's inputs. Removed at a normal exit; a crash leaves it for inspection.
inline const std::filesystem::path& tempDir()
{
  static const std::filesystem::path dir = [] {
    std::filesystem::path d = std::filesystem::temp_directory_path() / ("pldm_fuzz_" + std::to_string(::getpid()));
    std::filesystem::create_directories(d);
    std::atexit([] {
      std::error_code ec;
      std::filesystem::remove_all(tempDir(), ec);
    });
    return d;
  }();
  return dir;
}

/// Writes `size` bytes to `name` in tempDir() (replacing the previous input) and returns its path. The loaders take
/// paths, so each input goes through a real file. A failed write is a broken harness, not a finding: abort loudly.
inline std::string writeTemp(const std::string& name, const uint8_t* data, size_t size)
{
  const std::string path = (tempDir() / name).string();
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (!f || (size > 0 && std::fwrite(data, 1, size, f) != size) || std::fclose(f) != 0)
  {
    std::fprintf(stderr, "fuzz harness: cannot write %s\n", path.c_str());
    std::abort();
  }
  return path;
}

inline std::string writeTemp(const std::string& name, const std::string& text)
{
  return writeTemp(name, reinterpret_cast<const uint8_t*>(text.data()), text.size());
}

/// Runs `f`; true if it returned, false if it refused the input with `E`. Any other exception propagates.
template <class E, class F>
bool accepts(F&& f)
{
  try
  {
    f();
    return true;
  }
  catch (const E&)
  {
    return false;
  }
}

/// Like accepts(), for a call whose refusal may be either of two documented types (e.g. loadLayoutFile: a YAML
/// problem is a ConfigError, a bad layout a LayoutError).
template <class E1, class E2, class F>
bool accepts2(F&& f)
{
  try
  {
    f();
    return true;
  }
  catch (const E1&)
  {
    return false;
  }
  catch (const E2&)
  {
    return false;
  }
}

}  // namespace pldm_fuzz
