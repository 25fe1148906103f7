#pragma once
/// @file torch_runtime.h
/// Process-wide libtorch set-up that every pldm tool and node performs first: a caching CPU allocator (fresh page
/// faults cost ~16 us each on these VMs, which made libtorch 10x slower), an explicit thread count (libtorch starts
/// at 1 here, and 2 threads lose badly when the other core is busy), and a check of which BLAS is loaded.

#include <cstdint>
#include <string>

namespace pldm
{
namespace runtime
{
/// Options for initTorchRuntime().
struct RuntimeOptions
{
  int threads = 1;               ///< intra-op threads (also OpenMP/OpenBLAS); 1 is the safe default on 2 shared cores
  bool caching_allocator = true;  ///< install the caching CPU allocator
};

/// What is in effect after initTorchRuntime().
struct RuntimeInfo
{
  int threads = 0;
  bool caching_allocator = false;
  std::string blas_library;  ///< path of the loaded libblas.so.3 (resolved), or "" if none is mapped
  std::string blas_config;   ///< openblas_get_config() if OpenBLAS is loaded, else ""
  bool openblas = false;
  bool openblas_openmp = false;
};

/// Idempotent; the first call installs the allocator. `threads` <= 0 means "leave as is".
RuntimeInfo initTorchRuntime(const RuntimeOptions& options);
/// The current state, without changing anything.
RuntimeInfo runtimeInfo();
/// One log line describing `info`.
std::string describe(const RuntimeInfo& info);

/// Counters of the caching allocator (for tests and benchmarks).
struct AllocatorStats
{
  int64_t allocations = 0;  ///< allocate() calls
  int64_t cache_hits = 0;   ///< served from a cached block without touching fresh memory
  int64_t bytes_cached = 0; ///< bytes currently held in free lists
};
AllocatorStats allocatorStats();

}  // namespace runtime
}  // namespace pldm
