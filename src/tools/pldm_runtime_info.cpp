// pldm_runtime_info: prints the libtorch runtime pldm sets up (threads, allocator, BLAS) as one JSON line.

#include "pldm/runtime/torch_runtime.h"
#include "tool_common.h"

#include <nlohmann/json.hpp>

#include <cstdio>

int main(int argc, char** argv)
{
  CLI::App app{"Show the libtorch runtime (threads, caching allocator, BLAS library)."};
  int threads = 1;
  app.add_option("--threads", threads, "intra-op threads to set")->check(CLI::PositiveNumber);
  return pldm::tools::runTool("pldm_runtime_info", app, argc, argv, [&]() {
    const auto info = pldm::runtime::initTorchRuntime({threads, true});
    std::fprintf(stderr, "%s\n", pldm::runtime::describe(info).c_str());
    const nlohmann::json j = {{"threads", info.threads},       {"caching_allocator", info.caching_allocator},
                              {"blas_library", info.blas_library}, {"blas_config", info.blas_config},
                              {"openblas", info.openblas},     {"openblas_openmp", info.openblas_openmp}};
    std::printf("%s\n", j.dump().c_str());
    return info.openblas ? 0 : 3;
  });
}
