// pldm_latent_map: the planner's goal cost over the whole Two-Rooms map. For every pixel position p it writes
// mean_d (h(obs(p)) - h(obs(goal)))_d^2, the per-step goal cost MPPI minimises, as a CSV grid; `pldm_plot latent`
// draws it. A usable latent geometry has a basin that reaches across the map; a flat plateau means no signal.

#include "pldm/builtins.h"
#include "pldm/envs/two_rooms/eval.h"
#include "pldm/runtime/torch_runtime.h"
#include "pldm/train/checkpoint.h"
#include "tool_common.h"

#include <cstdio>
#include <fstream>

int main(int argc, char** argv)
{
  CLI::App app{"Write the latent goal cost over every position of the Two-Rooms map (CSV)."};
  std::string checkpoint, output;
  std::vector<double> goal;
  int threads = 1;
  app.add_option("--checkpoint", checkpoint, "checkpoint.pt")->required()->check(CLI::ExistingFile);
  app.add_option("--goal", goal, "goal position x y in pixels")->expected(2)->required();
  app.add_option("--output", output, "CSV path: one row per y, one column per x, over the free box")->required();
  app.add_option("--threads", threads, "torch threads")->check(CLI::PositiveNumber);
  return pldm::tools::runTool("pldm_latent_map", app, argc, argv, [&]() {
    pldm::registerBuiltins();
    pldm::runtime::initTorchRuntime({threads, true});
    auto lm = pldm::train::loadModel(checkpoint);
    const pldm::env::TwoRoomsGeometry g = pldm::env::trainedGeometry(lm.meta.config);
    const int lo = static_cast<int>(g.borderLow()) + 1, hi = static_cast<int>(g.borderHigh()) - 1;
    if (goal[0] <= lo - 1 || goal[0] >= hi + 1 || goal[1] <= lo - 1 || goal[1] >= hi + 1)
      throw std::invalid_argument(fmt::format("--goal ({}, {}) is outside the free box ({}, {})", goal[0], goal[1],
                                              lo - 1, hi + 1));
    const int64_t obs_size = 2LL * g.img_size * g.img_size;
    std::vector<uint8_t> obs(static_cast<size_t>(obs_size) * (hi - lo + 1));
    pldm::env::renderObservation(g, Eigen::Vector2d(goal[0], goal[1]), obs.data());
    const auto zg = pldm::eval::encodeObservations(lm.model, lm.meta.normalizer, obs.data(), 1, g.img_size).flatten(1);
    std::ofstream out(output);
    out << "# goal cost mean_d (z - z_goal)^2; rows y = " << lo << ".." << hi << ", columns x = " << lo << ".." << hi
        << ", goal " << goal[0] << " " << goal[1] << "\n";
    for (int y = lo; y <= hi; ++y)
    {
      int n = 0;
      for (int x = lo; x <= hi; ++x, ++n)
        pldm::env::renderObservation(g, Eigen::Vector2d(x, y), obs.data() + n * obs_size);
      const auto z = pldm::eval::encodeObservations(lm.model, lm.meta.normalizer, obs.data(), n, g.img_size).flatten(1);
      const auto d = (z - zg).pow(2).mean(1);
      for (int i = 0; i < n; ++i)
        out << (i ? "," : "") << d[i].item<float>();
      out << "\n";
    }
    std::printf("{\"output\": \"%s\", \"x_range\": [%d, %d], \"y_range\": [%d, %d]}\n", output.c_str(), lo, hi, lo, hi);
    return 0;
  });
}
