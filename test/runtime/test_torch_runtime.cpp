// The libtorch runtime: OpenBLAS (OpenMP build) must be the BLAS in use, the caching allocator must serve
// repeated allocations from its cache, and the thread count must follow the option.

#include "pldm/runtime/torch_runtime.h"

#include <gtest/gtest.h>
#include <torch/torch.h>

namespace pldm
{
namespace runtime
{
TEST(TorchRuntime, OpenBlasOpenMpIsTheBlasInUse)
{
  const RuntimeInfo info = initTorchRuntime({1, true});
  // A matmul large enough to go through BLAS gemm, checked against a hand-computed result.
  const auto a = torch::ones({128, 64});
  const auto b = torch::full({64, 32}, 2.0);
  const auto c = torch::mm(a, b);
  EXPECT_FLOAT_EQ(c.index({5, 7}).item<float>(), 128.0f);
  const RuntimeInfo after = runtimeInfo();
  ASSERT_FALSE(after.blas_library.empty()) << "no libblas.so.3 is mapped into the process";
  EXPECT_TRUE(after.openblas) << "BLAS in use is " << after.blas_library
                              << ", not OpenBLAS: run scripts/install_deps.sh (libopenblas0-openmp)";
  EXPECT_TRUE(after.openblas_openmp) << after.blas_library << " / " << after.blas_config;
  EXPECT_NE(after.blas_library.find("openblas-openmp"), std::string::npos) << after.blas_library;
  EXPECT_TRUE(info.caching_allocator);
}

TEST(TorchRuntime, ThreadCountFollowsTheOption)
{
  initTorchRuntime({2, true});
  EXPECT_EQ(at::get_num_threads(), 2);
  initTorchRuntime({1, true});
  EXPECT_EQ(at::get_num_threads(), 1);
}

TEST(TorchRuntime, CachingAllocatorReusesBlocks)
{
  initTorchRuntime({1, true});
  { auto warm = torch::empty({1 << 20}); }
  const AllocatorStats before = allocatorStats();
  for (int i = 0; i < 10; ++i)
  {
    auto t = torch::empty({1 << 20});  // 4 MiB, same bucket each time
    t.fill_(1.0f);
  }
  const AllocatorStats after = allocatorStats();
  EXPECT_GE(after.allocations - before.allocations, 10);
  EXPECT_GE(after.cache_hits - before.cache_hits, 10);
  EXPECT_GT(after.bytes_cached, 0);
}

}  // namespace runtime
}  // namespace pldm
