/// @file fuzz_bag.cpp
/// Fuzzes the rosbag reader of pldm_bag_to_dataset and world_model_trainer (src/ros/bag_stream.cpp):
/// readBagStream() with the default topics, the default Two-Rooms frame and the simulator's default 10 Hz. It
/// documents std::runtime_error "on any problem" (rosbag::BagException and ROS serialisation errors are
/// runtime_errors too, and it rewraps the former), so that is the refusal; std::bad_alloc, std::length_error, a
/// std::logic_error and any sanitizer report are findings.
///
/// Limit: no seed corpus is generated (make_corpus does not link rosbag); record one with
/// `rosbag record -O test/fuzz/corpus/bag/seed.bag /odom /applied_cmd` (kept under 20 KB) or start from none.

#include "fuzz_util.h"

#include "../../src/ros/bag_stream.h"

#include <cmath>
#include <stdexcept>
#include <string>

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size)
{
  const std::string path = pldm_fuzz::writeTemp("input.bag", data, size);
  const pldm_ros::BagTopics topics;
  const pldm::env::TwoRoomsFrame frame;
  pldm_ros::BagStream s;
  if (pldm_fuzz::accepts<std::runtime_error>([&] { s = pldm_ros::readBagStream(path, topics, frame, 10.0); }))
  {
    // readBagStream promises both streams non-empty on success.
    PLDM_FUZZ_EXPECT(!s.states.empty() && !s.actions.empty());
  }
  return 0;
}
