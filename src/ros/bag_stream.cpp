#include "bag_stream.h"

#include <geometry_msgs/TwistStamped.h>
#include <nav_msgs/Odometry.h>
#include <rosbag/bag.h>
#include <rosbag/view.h>

#include <fmt/format.h>

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <stdexcept>

namespace pldm_ros
{
namespace
{
/// A bag (format 2.0) is a magic line, then records: a 4-byte little-endian header length, the header, a 4-byte data
/// length, the data. rosbag sizes its buffers from these lengths and aborts (an assert in rosbag::Buffer) when a
/// corrupt one asks for more memory than there is, so every top-level length is checked against the file first.
void checkRecordLengths(const std::string& path)
{
  std::ifstream in(path, std::ios::binary);
  std::string magic;
  if (!std::getline(in, magic) || magic.rfind("#ROSBAG V", 0) != 0)
    return;  // not a bag at all: rosbag's own error says so
  const uint64_t size = std::filesystem::file_size(path);
  uint64_t pos = static_cast<uint64_t>(in.tellg());
  while (pos < size)
    for (const char* part : {"header", "data"})
    {
      uint32_t len = 0;  // little-endian on disk, as on every host ROS 1 runs on
      in.seekg(static_cast<std::streamoff>(pos));
      if (!in.read(reinterpret_cast<char*>(&len), sizeof(len)))
        throw std::runtime_error(fmt::format("{}: not a readable bag (a record is cut short at byte {})", path, pos));
      if (len > size - pos - sizeof(len))
        throw std::runtime_error(fmt::format(
            "{}: not a readable bag (the {} length {} at byte {} runs past the end of the file)", path, part, len, pos));
      pos += sizeof(len) + len;
    }
}
}  // namespace

BagStream readBagStream(const std::string& path, const BagTopics& topics, const pldm::env::TwoRoomsFrame& frame,
                        double sim_rate)
{
  if (!std::filesystem::is_regular_file(path))
    throw std::runtime_error(fmt::format("{}: no such bag file", path));
  if (!(sim_rate > 0.0))
    throw std::runtime_error(fmt::format("sim_rate must be positive, got {}", sim_rate));
  if (!ros::Time::isValid())
    ros::Time::init();  // rosbag needs a clock, not a master
  checkRecordLengths(path);
  BagStream out;
  try
  {
    rosbag::Bag bag(path, rosbag::bagmode::Read);
    rosbag::View view(bag, rosbag::TopicQuery(std::vector<std::string>{topics.odom, topics.applied_cmd}));
    for (const rosbag::MessageInstance& m : view)
    {
      if (m.getTopic() == topics.odom)
      {
        const auto o = m.instantiate<nav_msgs::Odometry>();
        if (!o)
          throw std::runtime_error(fmt::format("topic {} holds {}, not nav_msgs/Odometry", topics.odom, m.getDataType()));
        const Eigen::Vector2d px = frame.toPixel({o->pose.pose.position.x, o->pose.pose.position.y});
        out.states.push_back({static_cast<int64_t>(o->header.stamp.toNSec()), static_cast<float>(px.x()),
                              static_cast<float>(px.y())});
      }
      else
      {
        const auto t = m.instantiate<geometry_msgs::TwistStamped>();
        if (!t)
          throw std::runtime_error(fmt::format("topic {} holds {}, not geometry_msgs/TwistStamped", topics.applied_cmd,
                                               m.getDataType()));
        const Eigen::Vector2d a = frame.velocityToAction({t->twist.linear.x, t->twist.linear.y}, 1.0 / sim_rate);
        out.actions.push_back({static_cast<int64_t>(t->header.stamp.toNSec()), static_cast<float>(a.x()),
                               static_cast<float>(a.y())});
      }
    }
  }
  catch (const rosbag::BagException& e)
  {
    throw std::runtime_error(fmt::format("{}: not a readable bag ({})", path, e.what()));
  }
  catch (const std::bad_alloc&)
  {
    // A corrupt length inside a chunk (the top-level ones are checked above) can still make rosbag's containers
    // ask for more memory than there is.
    throw std::runtime_error(fmt::format("{}: not a readable bag (a record length is corrupt)", path));
  }
  if (out.states.empty())
    throw std::runtime_error(fmt::format("{}: no nav_msgs/Odometry messages on {}", path, topics.odom));
  if (out.actions.empty())
    throw std::runtime_error(fmt::format("{}: no geometry_msgs/TwistStamped messages on {}", path, topics.applied_cmd));
  return out;
}

pldm::data::TrajectoryDataset bagsToDataset(const std::vector<std::string>& paths, const BagTopics& topics,
                                            const pldm::env::TwoRoomsFrame& frame, double sim_rate,
                                            const pldm::data::StreamDatasetOptions& options, std::string* report)
{
  pldm::data::TrajectoryDataset all;
  std::string text;
  for (const auto& p : paths)
  {
    const BagStream s = readBagStream(p, topics, frame, sim_rate);
    pldm::data::StreamDatasetStats st;
    auto ds = pldm::data::datasetFromStream(s.states, s.actions, frame.geometry, options, &st);
    text += fmt::format("{}: {} states, {} actions ({} unmatched), {} lost states, {} gaps -> {} trajectories, {} rows "
                        "({} too short)\n", p, st.states, st.actions, st.unmatched_actions, st.lost_states, st.gaps,
                        st.trajectories, st.rows, st.dropped_short);
    if (all.numTrajectories() == 0)
    {
      all = std::move(ds);
      all.metadata["bags"] = nlohmann::json::array();
    }
    else
      all.appendAll(ds);
    all.metadata["bags"].push_back(p);
  }
  if (all.numTrajectories() == 0)
    throw std::runtime_error("no bag files given");
  all.metadata["metres_per_pixel"] = frame.metres_per_pixel;
  all.metadata["sim_rate"] = sim_rate;
  if (report)
    *report = text;
  return all;
}

}  // namespace pldm_ros
