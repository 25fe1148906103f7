// pldm_ant_expert: trains the Ant's directional expert with SAC (config/ant_umaze/expert.yaml), and runs its
// acceptance checks (docs/envs/ant_umaze.md). SIGINT / SIGTERM save a checkpoint and exit; --resume continues.

#include "pldm/envs/ant_umaze/expert.h"
#include "pldm/runtime/torch_runtime.h"
#include "tool_common.h"

#include <fmt/format.h>

#include <cmath>
#include <cstdio>

namespace
{
pldm::env::ExpertTrainOptions trainOptions(const std::string& config_path)
{
  const auto root = pldm::ConfigNode::loadFile(config_path);
  pldm::env::ExpertTrainOptions o;
  o.sac = pldm::methods::SacConfig::fromConfig(root.child("sac"));
  o.seed = static_cast<uint64_t>(root.getInt("seed", 0, 0, std::numeric_limits<int64_t>::max()));
  o.checkpoint_every = root.getInt("checkpoint_every", o.checkpoint_every, 1, 1000000000);
  o.log_every = root.getInt("log_every", o.log_every, 1, 1000000000);
  o.eval_every = root.getInt("eval_every", o.eval_every, 0, 1000000000);
  root.checkNoUnknownKeys();
  return o;
}
}  // namespace

int main(int argc, char** argv)
{
  CLI::App app{"The Ant's directional expert: train it with SAC (train), measure one (check), or snapshot a run (export)."};
  app.require_subcommand(1);
  auto* train = app.add_subcommand("train", "train (or --resume) the expert into an output folder");
  std::string config_path, output;
  bool resume = false;
  int64_t steps = -1;
  uint64_t seed_override = 0;
  bool has_seed = false;
  train->add_option("--config", config_path, "expert config YAML (config/ant_umaze/expert.yaml)")
      ->required()
      ->check(CLI::ExistingFile);
  train->add_option("--output", output, "output folder (checkpoint.pt, train.csv, expert.pt)")->required();
  train->add_flag("--resume", resume, "continue from <output>/checkpoint.pt");
  train->add_option("--steps", steps, "override sac.train_steps (a reduced-scale run)")->check(CLI::PositiveNumber);
  auto* seed_opt = train->add_option("--seed", seed_override, "override the config's seed");

  auto* check = app.add_subcommand("check", "the acceptance checks of a trained expert (one JSON line)");
  std::string expert_path;
  int episodes = 20, check_steps = 200;
  double noise = 1.0;
  uint64_t check_seed = 1;
  check->add_option("--expert", expert_path, "expert.pt")->required()->check(CLI::ExistingFile);
  check->add_option("--episodes", episodes, "ants, each with its own held random direction")->check(CLI::PositiveNumber);
  check->add_option("--steps", check_steps, "10 Hz steps per ant")->check(CLI::PositiveNumber);
  check->add_option("--noise", noise, "action noise std of the noisy check (the data protocol's 1.0)")
      ->check(CLI::NonNegativeNumber);
  check->add_option("--seed", check_seed, "seed of the check's ants and noise");

  auto* exp = app.add_subcommand("export", "write a training run's current actor as an expert.pt (to check a run)");
  std::string ckpt, exp_out;
  exp->add_option("--checkpoint", ckpt, "a run's checkpoint.pt")->required()->check(CLI::ExistingFile);
  exp->add_option("--output", exp_out, "expert.pt to write")->required();

  return pldm::tools::runTool("pldm_ant_expert", app, argc, argv, [&]() {
    const auto info = pldm::runtime::initTorchRuntime({1, true});
    std::fprintf(stderr, "[pldm_ant_expert] %s\n", pldm::runtime::describe(info).c_str());
    if (*exp)
    {
      pldm::env::exportExpert(ckpt, exp_out);
      std::printf("%s\n", nlohmann::json({{"expert", exp_out}, {"checkpoint", ckpt}}).dump().c_str());
      return 0;
    }
    if (*check)
    {
      const auto e = pldm::env::DirectionalExpert::load(expert_path);
      const auto c = pldm::env::checkExpert(e, episodes, check_steps, noise, check_seed);
      std::printf("%s\n", c.toJson().dump().c_str());
      return 0;
    }
    has_seed = seed_opt->count() > 0;
    auto o = trainOptions(config_path);
    if (steps > 0)
      o.sac.train_steps = steps;
    if (has_seed)
      o.seed = seed_override;
    o.output = output;
    o.resume = resume;
    const auto* stop = pldm::tools::stopOnSignals();
    const auto r = pldm::env::trainDirectionalExpert(o, stop, [](const pldm::env::ExpertProgress& p) {
      std::fprintf(stderr,
                   "[pldm_ant_expert] step %lld/%lld (%.1f%%) episodes %lld return %.2f critic %.4g alpha %.4g "
                   "entropy %.3g %.1f steps/s ETA %.0f min%s\n",
                   static_cast<long long>(p.step), static_cast<long long>(p.total), 100.0 * p.step / p.total,
                   static_cast<long long>(p.episodes), p.recent_return, p.losses.critic, p.losses.alpha,
                   p.losses.entropy, p.steps_per_second,
                   p.steps_per_second > 0 ? (p.total - p.step) / p.steps_per_second / 60.0 : 0.0,
                   std::isfinite(p.eval_speed) ? fmt::format(" speed {:.3f} m/s", p.eval_speed).c_str() : "");
    });
    nlohmann::json j = {{"steps", r.steps}, {"interrupted", r.interrupted}, {"seconds", r.seconds},
                        {"expert", r.expert}};
    std::printf("%s\n", j.dump().c_str());
    return r.interrupted ? 130 : 0;
  });
}
