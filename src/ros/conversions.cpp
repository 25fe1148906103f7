#include "conversions.h"

#include <cv_bridge/cv_bridge.h>
#include <fmt/format.h>
#include <opencv2/core.hpp>

#include <algorithm>
#include <cmath>

namespace pldm_ros
{
std::string poseToMap(const geometry_msgs::PoseStamped& pose, const std::string& map_frame, Eigen::Vector2d* xy)
{
  const auto& p = pose.pose.position;
  if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z))
    return fmt::format("the pose position ({}, {}, {}) is not finite", p.x, p.y, p.z);
  const auto& q = pose.pose.orientation;
  if (!std::isfinite(q.x) || !std::isfinite(q.y) || !std::isfinite(q.z) || !std::isfinite(q.w))
    return "the pose orientation is not finite";
  if (!pose.header.frame_id.empty() && pose.header.frame_id != map_frame &&
      pose.header.frame_id != "/" + map_frame)
    return fmt::format("the pose is in frame `{}`; give it in `{}` (or leave frame_id empty)", pose.header.frame_id,
                       map_frame);
  *xy = Eigen::Vector2d(p.x, p.y);
  return "";
}

sensor_msgs::Image observationToImage(const std::vector<uint8_t>& chw, int n, const ros::Time& stamp,
                                      const std::string& frame_id)
{
  auto hwc = pldm::env::toChannelsLast(chw.data(), 2, n, n);
  std_msgs::Header h;
  h.stamp = stamp;
  h.frame_id = frame_id;
  const cv::Mat m(n, n, CV_8UC2, hwc.data());
  return *cv_bridge::CvImage(h, "8UC2", m).toImageMsg();  // toImageMsg copies the pixels
}

sensor_msgs::Image observationToRgbImage(const std::vector<uint8_t>& chw, int n, const ros::Time& stamp,
                                         const std::string& frame_id)
{
  auto rgb = pldm::env::observationToRgb(chw.data(), n, n);
  std_msgs::Header h;
  h.stamp = stamp;
  h.frame_id = frame_id;
  const cv::Mat m(n, n, CV_8UC3, rgb.data());
  return *cv_bridge::CvImage(h, "rgb8", m).toImageMsg();
}

std::string imageToObservation(const sensor_msgs::Image& img, int n, std::vector<uint8_t>* chw)
{
  return imageToChannelsFirst(img, 2, n, chw);
}

std::string observationEncoding(int channels)
{
  return channels == 3 ? "rgb8" : fmt::format("8UC{}", channels);
}

sensor_msgs::Image channelsFirstToImage(const std::vector<uint8_t>& chw, int c, int n, const ros::Time& stamp,
                                       const std::string& frame_id)
{
  auto hwc = pldm::env::toChannelsLast(chw.data(), c, n, n);
  std_msgs::Header h;
  h.stamp = stamp;
  h.frame_id = frame_id;
  const cv::Mat m(n, n, CV_8UC(c), hwc.data());
  return *cv_bridge::CvImage(h, observationEncoding(c), m).toImageMsg();  // toImageMsg copies the pixels
}

std::string imageToChannelsFirst(const sensor_msgs::Image& img, int c, int n, std::vector<uint8_t>* chw)
{
  const std::string want = observationEncoding(c);
  if (img.encoding != want)
    return fmt::format("the image encoding is `{}`; the observation must be {} ({} interleaved uint8 channels)",
                       img.encoding, want, c);
  if (static_cast<int>(img.width) != n || static_cast<int>(img.height) != n)
    return fmt::format("the image is {}x{}; the model needs {}x{}", img.width, img.height, n, n);
  if (img.step < c * img.width || img.data.size() < static_cast<size_t>(img.step) * img.height)
    return fmt::format("the image data ({} bytes, step {}) is too short for {}x{}x{}", img.data.size(), img.step, n,
                       n, c);
  std::vector<uint8_t> hwc(static_cast<size_t>(c * n * n));
  for (int r = 0; r < n; ++r)
    std::copy_n(img.data.begin() + static_cast<std::ptrdiff_t>(r) * img.step, c * n, hwc.begin() + c * n * r);
  *chw = pldm::env::toChannelsFirst(hwc.data(), c, n, n);
  return "";
}

}  // namespace pldm_ros
