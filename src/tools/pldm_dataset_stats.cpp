// pldm_dataset_stats: summary statistics of a dataset file; the last stdout line is one JSON object.

#include "pldm/envs/two_rooms/dataset_stats.h"
#include "pldm/envs/two_rooms/generator.h"
#include "tool_common.h"

#include <cstdio>

int main(int argc, char** argv)
{
  CLI::App app{"Print statistics of a Two-Rooms dataset (.npz). The last line is one JSON object."};
  std::string path;
  app.add_option("file", path, "dataset .npz")->required();
  return pldm::tools::runTool("pldm_dataset_stats", app, argc, argv, [&]() {
    const pldm::data::TrajectoryDataset ds = pldm::data::loadDataset(path);
    const pldm::env::TwoRoomsGeometry g = pldm::data::datasetGeometry(ds);
    const auto s = pldm::data::computeStats(ds, g);
    std::printf("file: %s\n", path.c_str());
    std::printf("transitions (rows): %lld in %lld trajectories (length %lld..%lld)\n",
                static_cast<long long>(s.transitions), static_cast<long long>(s.trajectories),
                static_cast<long long>(s.min_length), static_cast<long long>(s.max_length));
    std::printf("door-passing trajectories: %.1f %%\n", 100.0 * s.door_passing_fraction);
    std::printf("trajectories entering the doorway: %.1f %% (states in the doorway: %.2f %%)\n",
                100.0 * s.doorway_entering_fraction, 100.0 * s.doorway_state_fraction);
    std::printf("mean max pairwise distance: %.2f px\n", s.mean_max_pairwise_distance_px);
    nlohmann::json j = s.toJson();
    j["file"] = path;
    std::printf("%s\n", j.dump().c_str());
    return 0;
  });
}
