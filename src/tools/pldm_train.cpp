// pldm_train: trains a world model from a config (config/two_rooms/train/*.yaml) into an output folder.
// SIGINT / SIGTERM save a checkpoint and exit; --resume continues from it (also after SIGKILL).
// Started as several processes by torchrun-style variables or by `srun`, it trains data-parallel (docs/scale.md).

#include "pldm/builtins.h"
#include "pldm/runtime/torch_runtime.h"
#include "pldm/train/trainer.h"
#include "tool_common.h"

#include <cstdio>

int main(int argc, char** argv)
{
  CLI::App app{"Train a model on an offline dataset: the method the config names (`method:`; PLDM by default) or a baseline."};
  std::string config_path, output;
  bool resume = false;
  int threads = 0;
  int64_t max_steps = -1;
  app.add_option("--config", config_path, "training config YAML, e.g. config/two_rooms/train/fast.yaml or config/point_maze/train/fast_5maps.yaml")
      ->required()
      ->check(CLI::ExistingFile);
  app.add_option("--output", output, "output folder (checkpoint.pt, losses.csv, config.json, probe.pt)")->required();
  app.add_flag("--resume", resume, "continue from <output>/checkpoint.pt");
  app.add_option("--threads", threads, "override run.threads")->check(CLI::PositiveNumber);
  app.add_option("--max-steps", max_steps, "override optim.max_steps (a reduced-scale run)")->check(CLI::PositiveNumber);
  return pldm::tools::runTool("pldm_train", app, argc, argv, [&]() {
    pldm::registerBuiltins();
    auto cfg = pldm::train::TrainConfig::fromFile(config_path);
    if (threads > 0)
      cfg.run.threads = threads;
    if (max_steps > 0)
      cfg.optim.max_steps = max_steps;
    const auto info = pldm::runtime::initTorchRuntime({cfg.run.threads, true});
    std::fprintf(stderr, "[pldm_train] %s\n", pldm::runtime::describe(info).c_str());
    const auto* stop = pldm::tools::stopOnSignals();
    const auto pg = pldm::train::ProcessGroupConfig::fromEnvironment();
    std::shared_ptr<pldm::train::Collective> group;
    if (pg.distributed())
    {
      pldm::train::checkDataParallel(cfg, pg.world_size);
      std::fprintf(stderr, "[pldm_train] data-parallel: %s\n", pg.describe().c_str());
      group = pldm::train::joinProcessGroup(pg);
    }
    pldm::train::Trainer trainer(cfg, output, resume, nullptr, group);
    const auto r = trainer.run(stop);
    if (pg.rank != 0)
      return r.interrupted ? 130 : 0;  // rank 0 reports for the run
    nlohmann::json j = {{"checkpoint", r.checkpoint}, {"steps", r.steps},  {"interrupted", r.interrupted},
                        {"seconds", r.seconds},       {"final_losses", r.final_losses}, {"threads", info.threads}};
    if (r.world_size > 1)
      j["data_parallel"] = {{"world_size", r.world_size}, {"allreduce_seconds", r.allreduce_seconds},
                            {"allreduce_floats", r.allreduce_floats}};
    std::printf("%s\n", j.dump().c_str());
    return r.interrupted ? 130 : 0;
  });
}
