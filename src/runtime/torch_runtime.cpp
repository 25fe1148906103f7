#include "pldm/runtime/torch_runtime.h"

#include <ATen/Parallel.h>
#include <c10/core/Allocator.h>
#include <c10/core/CPUAllocator.h>
#include <dlfcn.h>
#include <fmt/format.h>
#include <link.h>
#include <sys/mman.h>

#include <atomic>
#include <cstdlib>
#include <filesystem>
#include <mutex>
#include <unordered_map>
#include <vector>

namespace pldm
{
namespace runtime
{
namespace
{
/// Size-bucketed free lists that never return memory to the OS: activations of the same shapes recur every
/// step, so after warm-up no allocation touches fresh pages.
class CachingCpuAllocator final : public c10::Allocator
{
public:
  static CachingCpuAllocator& instance()
  {
    static CachingCpuAllocator a;
    return a;
  }

  c10::DataPtr allocate(size_t n) const override
  {
    void* p = allocRaw(n);
    return {p, p, &CachingCpuAllocator::deleter, c10::Device(c10::DeviceType::CPU)};
  }
  // Must be non-null: oneDNN allocates through raw_allocate()/raw_deallocate().
  c10::DeleterFnPtr raw_deleter() const override { return &CachingCpuAllocator::deleter; }

  AllocatorStats stats() const
  {
    std::lock_guard<std::mutex> g(mu_);
    AllocatorStats s;
    s.allocations = allocations_;
    s.cache_hits = hits_;
    s.bytes_cached = bytes_cached_;
    return s;
  }

private:
  static constexpr size_t kHuge = size_t(2) << 20;
  static size_t roundSize(size_t n)
  {
    if (n == 0)
      n = 1;
    if (n < 4096)
      return (n + 63) & ~size_t(63);
    if (n < kHuge)
      return (n + 4095) & ~size_t(4095);
    return (n + kHuge - 1) & ~(kHuge - 1);
  }

  void* allocRaw(size_t n) const
  {
    const size_t sz = roundSize(n);
    {
      std::lock_guard<std::mutex> g(mu_);
      ++allocations_;
      auto it = free_.find(sz);
      if (it != free_.end() && !it->second.empty())
      {
        void* p = it->second.back();
        it->second.pop_back();
        ++hits_;
        bytes_cached_ -= static_cast<int64_t>(sz);
        return p;
      }
    }
    void* p = std::aligned_alloc(sz >= kHuge ? kHuge : 64, sz);
    if (!p)
      throw std::bad_alloc();
    if (sz >= kHuge)
      madvise(p, sz, MADV_HUGEPAGE);  // THP is in "madvise" mode on these VMs
    std::lock_guard<std::mutex> g(mu_);
    size_of_[p] = sz;
    return p;
  }

  static void deleter(void* p)
  {
    if (!p)
      return;
    auto& a = instance();
    std::lock_guard<std::mutex> g(a.mu_);
    auto it = a.size_of_.find(p);
    if (it == a.size_of_.end())
    {
      std::free(p);  // allocated before the allocator was installed
      return;
    }
    a.free_[it->second].push_back(p);
    a.bytes_cached_ += static_cast<int64_t>(it->second);
  }

  mutable std::mutex mu_;
  mutable std::unordered_map<size_t, std::vector<void*>> free_;
  mutable std::unordered_map<void*, size_t> size_of_;
  mutable int64_t allocations_ = 0, hits_ = 0, bytes_cached_ = 0;
};

std::atomic<bool> g_allocator_installed{false};

int findBlas(struct dl_phdr_info* info, size_t, void* data)
{
  const std::string name = info->dlpi_name ? info->dlpi_name : "";
  if (name.find("libblas.so") != std::string::npos || name.find("libopenblas") != std::string::npos)
  {
    auto* out = static_cast<std::string*>(data);
    if (out->empty())
    {
      std::error_code ec;
      const auto real = std::filesystem::canonical(name, ec);
      *out = ec ? name : real.string();
    }
  }
  return 0;
}
}  // namespace

RuntimeInfo runtimeInfo()
{
  RuntimeInfo info;
  info.threads = at::get_num_threads();
  info.caching_allocator = g_allocator_installed.load();
  dl_iterate_phdr(findBlas, &info.blas_library);
  using ConfigFn = char* (*)();
  if (auto fn = reinterpret_cast<ConfigFn>(dlsym(RTLD_DEFAULT, "openblas_get_config")))
  {
    info.openblas = true;
    info.blas_config = fn();
  }
  // Debian's OpenMP build lives under .../openblas-openmp/; its config string also says USE_OPENMP.
  info.openblas_openmp = info.openblas && (info.blas_library.find("openblas-openmp") != std::string::npos ||
                                           info.blas_config.find("OPENMP") != std::string::npos);
  return info;
}

RuntimeInfo initTorchRuntime(const RuntimeOptions& options)
{
  if (options.caching_allocator && !g_allocator_installed.exchange(true))
    c10::SetCPUAllocator(&CachingCpuAllocator::instance(), /*priority=*/10);
  if (options.threads > 0)
    at::set_num_threads(options.threads);
  return runtimeInfo();
}

std::string describe(const RuntimeInfo& info)
{
  return fmt::format("torch threads={} caching_allocator={} blas={} ({})", info.threads, info.caching_allocator,
                     info.blas_library.empty() ? "none" : info.blas_library,
                     info.openblas ? (info.openblas_openmp ? "OpenBLAS, OpenMP build" : "OpenBLAS, not OpenMP")
                                   : "NOT OpenBLAS: expect 5-40x slower matmuls; run scripts/install_deps.sh");
}

AllocatorStats allocatorStats()
{
  return CachingCpuAllocator::instance().stats();
}

}  // namespace runtime
}  // namespace pldm
