#pragma once
// Message <-> core-type conversions shared by the pldm ROS nodes (the only place ROS types meet core types).

#include "pldm/envs/two_rooms/sim.h"

#include <geometry_msgs/PoseStamped.h>
#include <sensor_msgs/Image.h>
#include <ros/time.h>

#include <Eigen/Core>

#include <cstdint>
#include <string>
#include <vector>

namespace pldm_ros
{
/// Reads a map-frame position from `pose`. Returns an empty string on success, else why it is unusable
/// (non-finite values, or a frame other than `map_frame`; an empty frame_id means `map_frame`).
std::string poseToMap(const geometry_msgs::PoseStamped& pose, const std::string& map_frame, Eigen::Vector2d* xy);

/// A channels-first 2 x H x W observation as an 8UC2 image (channels interleaved), via cv_bridge.
sensor_msgs::Image observationToImage(const std::vector<uint8_t>& chw, int img_size, const ros::Time& stamp,
                                      const std::string& frame_id);
/// The same observation as an rgb8 picture for rviz (walls grey, agent red).
sensor_msgs::Image observationToRgbImage(const std::vector<uint8_t>& chw, int img_size, const ros::Time& stamp,
                                         const std::string& frame_id);
/// An 8UC2 image back to a channels-first observation. Returns an empty string on success, else why the image
/// does not fit (encoding, size, step, data length).
std::string imageToObservation(const sensor_msgs::Image& img, int img_size, std::vector<uint8_t>* chw);

/// A channels-first observation as an image: 8UC2 for 2 channels (Two-Rooms), rgb8 for 3 (the maze's RGB frame).
sensor_msgs::Image channelsFirstToImage(const std::vector<uint8_t>& chw, int channels, int img_size,
                                       const ros::Time& stamp, const std::string& frame_id);
/// The image encoding of a `channels`-channel observation (8UC2 or rgb8).
std::string observationEncoding(int channels);
/// An 8UC2 (2 channels) or rgb8 (3 channels) image back to a channels-first observation. Returns an empty string on
/// success, else why the image does not fit (encoding, size, step, data length).
std::string imageToChannelsFirst(const sensor_msgs::Image& img, int channels, int img_size, std::vector<uint8_t>* chw);

}  // namespace pldm_ros
