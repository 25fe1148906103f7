// rostest: a random walk of two_rooms_sim recorded by `rosbag record` holds the expected topics and message
// counts, and pldm_bag_to_dataset (the library function and the tool) turns it into a dataset that loads.

#include "test_util.h"

#include "../../src/ros/bag_stream.h"
#include "pldm/common/rng.h"
#include "pldm/envs/two_rooms/loader.h"
#include "pldm/envs/two_rooms/generator.h"

#include <geometry_msgs/Twist.h>
#include <gtest/gtest.h>
#include <pldm/Teleport.h>
#include <ros/ros.h>
#include <rosbag/bag.h>
#include <rosbag/view.h>

#include <unistd.h>

#include <atomic>
#include <cstdlib>
#include <cmath>
#include <filesystem>
#include <future>
#include <map>
#include <thread>

namespace fs = std::filesystem;

namespace
{
constexpr double kRate = 20.0, kSeconds = 5.0;

TEST(BagTest, RecordedRandomWalkConvertsToADataset)
{
  ros::NodeHandle nh;
  ASSERT_TRUE(ros::service::waitForService("/two_rooms_sim/teleport", ros::Duration(20)));
  const fs::path dir = fs::temp_directory_path() / ("pldm_ros_test_bag_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  const std::string bag_path = (dir / "walk.bag").string();

  // A random-walk teleop: the heading drifts by small random turns at 1 m/s (0.5 px per 20 Hz step).
  ros::Publisher pub = nh.advertise<geometry_msgs::Twist>("cmd_vel", 10);
  ASSERT_TRUE(pldm_ros_test::waitFor([&] { return pub.getNumSubscribers() > 0; }, 10.0));
  std::atomic<bool> stop{false};
  std::thread teleop([&] {
    pldm::Rng rng(7);
    double heading = 0.0;
    while (!stop)
    {
      heading += rng.normal(0.0, 0.4);
      geometry_msgs::Twist t;
      t.linear.x = std::cos(heading);
      t.linear.y = std::sin(heading);
      pub.publish(t);
      ros::WallDuration(0.05).sleep();
    }
  });
  auto record = std::async(std::launch::async, [&] {
    const std::string cmd = "rosbag record -q --duration=" + std::to_string(kSeconds) + " -O " + bag_path +
                            " /odom /applied_cmd /observation __name:=test_bag_record";
    return std::system(cmd.c_str());
  });
  ros::WallDuration(kSeconds / 2).sleep();
  pldm::Teleport tp;  // a teleport mid-recording must split the data into two trajectories
  tp.request.pose = pldm_ros_test::pose(4.8, 3.2);
  ASSERT_TRUE(ros::service::call("/two_rooms_sim/teleport", tp));
  ASSERT_TRUE(tp.response.success) << tp.response.message;
  ASSERT_EQ(record.get(), 0) << "rosbag record failed";
  stop = true;
  teleop.join();
  ASSERT_TRUE(fs::exists(bag_path)) << "no bag at " << bag_path;

  // Topics and counts.
  std::map<std::string, int> counts;
  std::map<std::string, std::string> types;
  {
    rosbag::Bag bag(bag_path, rosbag::bagmode::Read);
    rosbag::View view(bag);
    for (const auto& m : view)
    {
      ++counts[m.getTopic()];
      types[m.getTopic()] = m.getDataType();
    }
  }
  EXPECT_EQ(types["/odom"], "nav_msgs/Odometry");
  EXPECT_EQ(types["/applied_cmd"], "geometry_msgs/TwistStamped");
  EXPECT_EQ(types["/observation"], "sensor_msgs/Image");
  const double expected = kRate * kSeconds;
  for (const char* t : {"/odom", "/applied_cmd", "/observation"})
  {
    EXPECT_GT(counts[t], 0.6 * expected) << t;
    EXPECT_LT(counts[t], 1.3 * expected) << t;
  }
  EXPECT_LE(std::abs(counts["/odom"] - counts["/applied_cmd"]), 3);
  EXPECT_LE(std::abs(counts["/odom"] - counts["/observation"]), 2);

  // Conversion through the tool, then the loader.
  const std::string npz = (dir / "walk.npz").string();
  const std::string cmd = std::string(PLDM_BIN_DIR) + "/pldm_bag_to_dataset --bag " + bag_path + " --output " + npz +
                          " --sim-rate " + std::to_string(kRate) + " > " + (dir / "convert.json").string();
  ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
  const auto ds = pldm::data::loadDataset(npz);
  EXPECT_GE(ds.numTrajectories(), 2) << "the teleport did not split the recording";
  EXPECT_GT(ds.rows(), counts["/odom"] - 4);
  EXPECT_LE(ds.rows(), counts["/odom"]);
  // Row t's action leads to row t+1's location, in pixels; away from walls the move equals the action.
  int checked = 0, exact = 0;
  for (int64_t k = 0; k < ds.numTrajectories(); ++k)
    for (int64_t t = ds.starts[k]; t + 1 < ds.starts[k + 1]; ++t)
    {
      const double ax = ds.actions[2 * t], ay = ds.actions[2 * t + 1];
      EXPECT_LE(std::hypot(ax, ay), 2.5 + 1e-3) << "row " << t << " exceeds the action bound";
      const double dx = ds.locations[2 * (t + 1)] - ds.locations[2 * t] - ax;
      const double dy = ds.locations[2 * (t + 1) + 1] - ds.locations[2 * t + 1] - ay;
      ++checked;
      exact += std::hypot(dx, dy) < 1e-3 ? 1 : 0;
    }
  ASSERT_GT(checked, 20);
  EXPECT_GT(exact, checked / 2) << "locations and actions are misaligned";

  // The in-process conversion gives the same dataset, and the window loader takes it.
  pldm::env::TwoRoomsFrame frame;
  pldm::data::StreamDatasetOptions opt;
  const auto same = pldm_ros::bagsToDataset({bag_path}, pldm_ros::BagTopics(), frame, kRate, opt, nullptr);
  EXPECT_EQ(same.rows(), ds.rows());
  EXPECT_EQ(same.starts, ds.starts);
  auto shared = std::make_shared<pldm::data::TrajectoryDataset>(ds);
  const auto g = pldm::data::datasetGeometry(ds);
  pldm::data::LoaderConfig lc;
  lc.window = 8;
  lc.batch_size = 4;
  const auto norm = pldm::data::fitNormalizer(ds, g, 200, 0);
  pldm::data::WindowLoader loader(shared, g, lc, norm);
  loader.startEpoch(0);
  pldm::data::WindowBatch batch;
  ASSERT_TRUE(loader.next(batch));
  EXPECT_EQ(batch.batch, 4);
  EXPECT_EQ(batch.window, 8);
  fs::remove_all(dir);
}

}  // namespace

int main(int argc, char** argv)
{
  return pldm_ros_test::runRosTests(argc, argv, "test_bag", 1);
}
