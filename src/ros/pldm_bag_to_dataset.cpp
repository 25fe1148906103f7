// pldm_bag_to_dataset: converts rosbags recorded from two_rooms_sim (odom + applied_cmd) into a pldm .npz dataset
// that pldm_train, pldm_dataset_stats and world_model_trainer load. The join rules live in the core
// (pldm::data::datasetFromStream); this tool only reads the bag and writes the file.

#include "bag_stream.h"

#include "../tools/tool_common.h"
#include "pldm/envs/two_rooms/dataset_stats.h"
#include "pldm/envs/two_rooms/generator.h"

#include <cstdio>

int main(int argc, char** argv)
{
  CLI::App app{"Convert two_rooms_sim rosbags into a pldm trajectory dataset (.npz)."};
  std::vector<std::string> bags;
  std::string output;
  pldm_ros::BagTopics topics;
  double mpp = 0.1, sim_rate = 10.0, max_gap = 0.0;
  int64_t split = 0, min_length = 2;
  app.add_option("--bag", bags, "bag file (repeat for several)")->required()->check(CLI::ExistingFile);
  app.add_option("--output", output, "dataset .npz to write")->required();
  app.add_option("--odom-topic", topics.odom, "nav_msgs/Odometry topic")->capture_default_str();
  app.add_option("--applied-topic", topics.applied_cmd, "geometry_msgs/TwistStamped topic of applied commands")
      ->capture_default_str();
  app.add_option("--metres-per-pixel", mpp, "the simulator's scale")->capture_default_str()->check(CLI::PositiveNumber);
  app.add_option("--sim-rate", sim_rate, "the simulator's step rate, Hz")->capture_default_str()->check(CLI::PositiveNumber);
  app.add_option("--split-length", split, "cut trajectories into pieces of at most N rows (0 = no cut)")
      ->capture_default_str()->check(CLI::NonNegativeNumber);
  app.add_option("--min-length", min_length, "drop trajectories shorter than N rows")->capture_default_str()
      ->check(CLI::PositiveNumber);
  app.add_option("--max-gap", max_gap, "also start a new trajectory where states are this many seconds apart (0 = off)")
      ->capture_default_str()->check(CLI::NonNegativeNumber);
  return pldm::tools::runTool("pldm_bag_to_dataset", app, argc, argv, [&]() {
    pldm::env::TwoRoomsFrame frame;
    frame.metres_per_pixel = mpp;
    pldm::data::StreamDatasetOptions opt;
    opt.split_length = split;
    opt.min_length = min_length;
    opt.max_gap_s = max_gap;
    std::string report;
    const auto ds = pldm_ros::bagsToDataset(bags, topics, frame, sim_rate, opt, &report);
    std::fputs(report.c_str(), stderr);
    pldm::data::saveDataset(output, ds);
    nlohmann::json j = {{"output", output},
                        {"bags", bags},
                        {"trajectories", ds.numTrajectories()},
                        {"rows", ds.rows()},
                        {"stats", pldm::data::computeStats(ds, pldm::data::datasetGeometry(ds)).toJson()}};
    std::printf("%s\n", j.dump().c_str());
    return 0;
  });
}
