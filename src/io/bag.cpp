// The bag module (gtbuild-bag.so, GTBUILD_ROSBAG=ON; bag_module.hpp): ROS 1
// bag input through Debian's rosbag_storage. The only file that includes ROS
// headers; gtbuild_io reaches it through bag_client.cpp.
#include "bag_module.hpp"

#include <geometry_msgs/Transform.h>
#include <rosbag/bag.h>
#include <rosbag/view.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/Image.h>
#include <std_msgs/Float32.h>

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <map>
#include <mutex>
#include <set>

#include <Eigen/Geometry>

#include "gtbuild/config/errors.hpp"

namespace gtbuild {
namespace fs = std::filesystem;

namespace {

const std::set<std::string> kDepthEncodings = {"16UC1", "mono16", "32FC1"};
const std::set<std::string> kColourEncodings = {"rgb8", "bgr8", "rgba8", "bgra8"};       // found by themselves
const std::set<std::string> kColourNamed = {"rgb8", "bgr8", "rgba8", "bgra8", "mono8"};  // accepted when named

std::string time_text(std::int64_t ns) {
  char buf[48];
  std::snprintf(buf, sizeof buf, "%lld.%09lld s", static_cast<long long>(ns / 1000000000),
                static_cast<long long>(ns % 1000000000));
  return buf;
}

ros::Time ros_time(std::int64_t ns) {
  ros::Time t;
  t.fromNSec(static_cast<std::uint64_t>(ns));
  return t;
}

void open_bag(rosbag::Bag& bag, const fs::path& file) {
  try {
    bag.open(file.string(), rosbag::bagmode::Read);
  } catch (const std::exception& e) {
    throw InputError(file.string(), std::string("cannot read the ROS bag: ") + e.what());
  }
}

/// The first message of `topic`, as T; null when the topic has none.
template <class T>
boost::shared_ptr<T> first_message(rosbag::Bag& bag, const std::string& topic, const fs::path& file) {
  rosbag::View view(bag, rosbag::TopicQuery(topic));
  for (const rosbag::MessageInstance& m : view) {
    boost::shared_ptr<T> msg;
    try {
      msg = m.instantiate<T>();
    } catch (const std::exception& e) {
      throw InputError(file.string(), "topic " + topic + " at " +
                                          time_text(static_cast<std::int64_t>(m.getTime().toNSec())) +
                                          ": cannot decode: " + e.what());
    }
    if (!msg)
      throw InputError(file.string(), "topic " + topic + ": a " + m.getDataType() + ", not a " +
                                          ros::message_traits::DataType<T>::value());
    return msg;
  }
  return nullptr;
}

/// The bag's topics and their message types.
std::map<std::string, std::string> topics_of(rosbag::Bag& bag) {
  std::map<std::string, std::string> out;
  rosbag::View all(bag);
  for (const rosbag::ConnectionInfo* c : all.getConnections()) out[c->topic] = c->datatype;
  return out;
}

/// The namespaces around `topic`, nearest first: /a/b/c -> /a/b, /a.
std::vector<std::string> parents(const std::string& topic) {
  std::vector<std::string> out;
  std::string t = topic;
  for (std::size_t p = t.rfind('/'); p != std::string::npos && p > 0; p = t.rfind('/')) {
    t = t.substr(0, p);
    out.push_back(t);
  }
  return out;
}

/// camera_info beside an image topic: <ns>/camera_info (ROS) or <ns>/info/camera_info
/// (RealSense), in the nearest namespace that has one.
std::string find_info_topic(const std::string& image_topic, const std::map<std::string, std::string>& topics) {
  for (const std::string& ns : parents(image_topic))
    for (const char* leaf : {"/camera_info", "/info/camera_info"}) {
      const auto it = topics.find(ns + leaf);
      if (it != topics.end() && it->second == "sensor_msgs/CameraInfo") return it->first;
    }
  return "";
}

std::string normalized_model(std::string m) {
  std::string out;
  for (char c : m)
    if (std::isalnum(static_cast<unsigned char>(c)))
      out += static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return out;
}

/// A sensor_msgs/CameraInfo as intrinsics with distortion. Throws InputError naming the topic.
CameraIntrinsics camera_of(const sensor_msgs::CameraInfo& info, const std::string& topic, const fs::path& file) {
  const std::string where = "topic " + topic;
  CameraIntrinsics c;
  c.fx = info.K[0];
  c.cx = info.K[2];
  c.fy = info.K[4];
  c.cy = info.K[5];
  if (c.fx == 0.0 && c.fy == 0.0)
    throw InputError(file.string(), where + ": K is zero (an uncalibrated camera): give the camera in camera.json");
  c.width = static_cast<int>(info.width);
  c.height = static_cast<int>(info.height);
  const std::vector<double>& d = info.D;
  bool zero = true;
  for (double x : d) zero = zero && x == 0.0;
  if (!zero) {
    const std::string model = normalized_model(info.distortion_model);
    const bool brown = model == "plumbbob" || model == "brownconrady";
    const bool rational = model == "rationalpolynomial";
    bool tail_zero = true;
    for (std::size_t i = 5; i < d.size(); ++i) tail_zero = tail_zero && d[i] == 0.0;
    if (!(brown || rational) || d.size() < 4 || !tail_zero)
      throw InputError(file.string(), where + ": distortion model '" + info.distortion_model + "' with " +
                                          std::to_string(d.size()) +
                                          " coefficients: only Brown-Conrady (plumb_bob: k1, k2, p1, p2, k3) is "
                                          "supported; give the camera in camera.json");
    c.distortion.k1 = d[0];
    c.distortion.k2 = d[1];
    c.distortion.p1 = d[2];
    c.distortion.p2 = d[3];
    if (d.size() > 4) c.distortion.k3 = d[4];
  }
  try {
    c.validate();
  } catch (const std::invalid_argument& e) {
    throw InputError(file.string(), where + ": " + e.what());
  }
  return c;
}

/// A RealSense recording's extrinsics of the stream of `image_topic`:
/// <stream>/tf/<reference> (geometry_msgs/Transform, reference -> stream).
struct StreamPose {
  std::string reference;
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();
};
std::optional<StreamPose> realsense_pose(rosbag::Bag& bag, const std::string& image_topic,
                                         const std::map<std::string, std::string>& topics, const fs::path& file) {
  for (const std::string& ns : parents(image_topic)) {
    const std::string prefix = ns + "/tf/";
    for (const auto& [topic, type] : topics) {
      if (topic.rfind(prefix, 0) != 0 || type != "geometry_msgs/Transform") continue;
      const auto tf = first_message<geometry_msgs::Transform>(bag, topic, file);
      if (!tf) continue;
      StreamPose p;
      p.reference = topic.substr(prefix.size());
      const Eigen::Quaterniond q(tf->rotation.w, tf->rotation.x, tf->rotation.y, tf->rotation.z);
      if (!(std::abs(q.norm() - 1.0) < 1e-3))
        throw InputError(file.string(), "topic " + topic + ": the rotation is not a unit quaternion");
      p.rotation = q.normalized().toRotationMatrix();
      p.translation = Eigen::Vector3d(tf->translation.x, tf->translation.y, tf->translation.z);
      return p;
    }
  }
  return std::nullopt;
}

/// RealSense "Depth Units" of the sensor of `depth_topic` [m per unit].
std::optional<double> realsense_depth_units(rosbag::Bag& bag, const std::string& depth_topic,
                                            const std::map<std::string, std::string>& topics, const fs::path& file) {
  for (const std::string& ns : parents(depth_topic)) {
    const std::string topic = ns + "/option/Depth Units/value";
    const auto it = topics.find(topic);
    if (it == topics.end() || it->second != "std_msgs/Float32") continue;
    const auto v = first_message<std_msgs::Float32>(bag, topic, file);
    if (!v) continue;
    if (!(v->data > 0.0f && v->data < 1.0f))
      throw InputError(file.string(), "topic " + topic + ": depth units " + std::to_string(v->data) + " m");
    // The float's shortest decimal (0.001f -> 0.001): the scale a PNG export of the recording would have.
    char buf[32];
    const auto end = std::to_chars(buf, buf + sizeof buf, v->data).ptr;
    return std::strtod(std::string(buf, end).c_str(), nullptr);
  }
  return std::nullopt;
}

/// The image topics of the bag with the encoding of their first message.
std::map<std::string, std::string> image_encodings(rosbag::Bag& bag, const std::map<std::string, std::string>& topics,
                                                   const fs::path& file) {
  std::map<std::string, std::string> out;
  for (const auto& [topic, type] : topics) {
    if (type != "sensor_msgs/Image") continue;
    const auto first = first_message<sensor_msgs::Image>(bag, topic, file);
    if (first) out[topic] = first->encoding;
  }
  return out;
}

std::string topic_list(const std::map<std::string, std::string>& encodings, const std::set<std::string>& allowed) {
  std::string s;
  for (const auto& [t, e] : encodings)
    if (allowed.count(e)) s += (s.empty() ? "" : ", ") + t + " (" + e + ")";
  return s;
}

/// The one image topic with an encoding in `allowed`; "" when none; an error when several.
std::string the_one_topic(const std::map<std::string, std::string>& encodings, const std::set<std::string>& allowed,
                          const char* what, const char* item, const fs::path& file) {
  std::string found;
  int n = 0;
  for (const auto& [t, e] : encodings)
    if (allowed.count(e)) found = t, ++n;
  if (n > 1)
    throw InputError(file.string(), std::string("several ") + what +
                                        " image topics: " + topic_list(encodings, allowed) + "; name one with " + item);
  return found;
}

std::vector<std::int64_t> times_of(rosbag::Bag& bag, const std::string& topic) {
  std::vector<std::int64_t> out;
  rosbag::View view(bag, rosbag::TopicQuery(topic));
  for (const rosbag::MessageInstance& m : view) out.push_back(static_cast<std::int64_t>(m.getTime().toNSec()));
  std::sort(out.begin(), out.end());
  return out;
}

std::string stem_of(std::size_t i, std::size_t n) {
  int digits = 4;
  for (std::size_t x = n > 0 ? n - 1 : 0; x >= 10000; x /= 10) ++digits;
  std::string out = std::to_string(i);
  if (out.size() < static_cast<std::size_t>(digits)) out.insert(0, static_cast<std::size_t>(digits) - out.size(), '0');
  return out;
}

bool host_big_endian() {
  const std::uint16_t x = 1;
  std::uint8_t b;
  std::memcpy(&b, &x, 1);
  return b == 0;
}

/// The pixel rows of an image message, checked against its size.
void check_layout(const sensor_msgs::Image& im, std::size_t bytes_per_pixel, const std::string& where) {
  if (im.width == 0 || im.height == 0) throw std::runtime_error(where + ": an image without pixels");
  if (im.width > 16384 || im.height > 16384) throw std::runtime_error(where + ": an image larger than 16384 px a side");
  if (im.step < im.width * bytes_per_pixel)
    throw std::runtime_error(where + ": row step " + std::to_string(im.step) + " bytes is less than " +
                             std::to_string(im.width) + " pixels of " + std::to_string(bytes_per_pixel) + " bytes");
  if (im.data.size() < static_cast<std::size_t>(im.step) * im.height)
    throw std::runtime_error(where + ": " + std::to_string(im.data.size()) + " bytes of data for " +
                             std::to_string(im.height) + " rows of " + std::to_string(im.step) + " bytes");
}

DepthImage depth_of(const sensor_msgs::Image& im, double scale, const std::string& where) {
  const bool f32 = im.encoding == "32FC1";
  if (!f32 && im.encoding != "16UC1" && im.encoding != "mono16")
    throw std::runtime_error(where + ": depth encoding '" + im.encoding + "' (expected 16UC1, mono16 or 32FC1)");
  const std::size_t bpp = f32 ? 4 : 2;
  check_layout(im, bpp, where);
  const bool swap = (im.is_bigendian != 0) != host_big_endian();
  DepthImage d(static_cast<int>(im.width), static_cast<int>(im.height), 0.0f);
  for (int v = 0; v < d.height(); ++v) {
    const std::uint8_t* src = im.data.data() + static_cast<std::size_t>(v) * im.step;
    float* dst = d.row(v);
    for (int u = 0; u < d.width(); ++u) {
      std::uint8_t b[4];
      std::memcpy(b, src + bpp * static_cast<std::size_t>(u), bpp);
      if (swap) std::reverse(b, b + bpp);
      if (f32) {
        float z;
        std::memcpy(&z, b, 4);
        // REP 117: NaN invalid, ±Inf out of range; 0 undefined as in the PNG form.
        if (std::isnan(z) || std::isinf(z) || z == 0.0f) continue;
        if (z < 0.0f)
          throw std::runtime_error(where + ": pixel (" + std::to_string(u) + ", " + std::to_string(v) + "): depth " +
                                   std::to_string(z) + " m");
        dst[u] = z;
      } else {
        std::uint16_t x;
        std::memcpy(&x, b, 2);
        dst[u] = static_cast<float>(x * scale);
      }
    }
  }
  return d;
}

RgbImage colour_of(const sensor_msgs::Image& im, const std::string& where) {
  const std::string& e = im.encoding;
  const std::size_t bpp = e == "mono8" ? 1 : (e == "rgba8" || e == "bgra8") ? 4 : 3;
  if (!kColourNamed.count(e))
    throw std::runtime_error(where + ": colour encoding '" + e + "' (expected rgb8, bgr8, rgba8, bgra8 or mono8)");
  check_layout(im, bpp, where);
  const bool bgr = e == "bgr8" || e == "bgra8";
  RgbImage out(static_cast<int>(im.width), static_cast<int>(im.height));
  for (int v = 0; v < out.height(); ++v) {
    const std::uint8_t* src = im.data.data() + static_cast<std::size_t>(v) * im.step;
    Rgb* dst = out.row(v);
    for (int u = 0; u < out.width(); ++u) {
      const std::uint8_t* p = src + bpp * static_cast<std::size_t>(u);
      if (bpp == 1)
        dst[u] = {p[0], p[0], p[0]};
      else if (bgr)
        dst[u] = {p[2], p[1], p[0]};
      else
        dst[u] = {p[0], p[1], p[2]};
    }
  }
  return out;
}

void scan_bag_file(const fs::path& file, const BagConfig& config, SequenceSource& s) {
  rosbag::Bag bag;
  open_bag(bag, file);
  try {
    const std::map<std::string, std::string> topics = topics_of(bag);
    const std::map<std::string, std::string> images = image_encodings(bag, topics, file);
    auto require_image_topic = [&](const std::string& topic, const char* item, const std::set<std::string>& allowed) {
      const auto t = topics.find(topic);
      if (t == topics.end())
        throw InputError(file.string(), std::string(item) + " " + topic + ": no such topic in the bag");
      if (t->second != "sensor_msgs/Image")
        throw InputError(file.string(),
                         std::string(item) + " " + topic + ": a " + t->second + " topic, not sensor_msgs/Image");
      const auto e = images.find(topic);
      if (e == images.end()) throw InputError(file.string(), std::string(item) + " " + topic + ": no messages");
      if (!allowed.count(e->second))
        throw InputError(file.string(), std::string(item) + " " + topic + ": encoding '" + e->second + "'");
      return e->second;
    };

    // The streams.
    BagStreams streams;
    if (!config.depth_topic.empty()) {
      streams.depth_topic = config.depth_topic;
    } else {
      streams.depth_topic = the_one_topic(images, kDepthEncodings, "depth", "Bag.DepthTopic", file);
      if (streams.depth_topic.empty()) {
        std::string all;
        for (const auto& [t, e] : images) all += (all.empty() ? "" : ", ") + t + " (" + e + ")";
        throw InputError(file.string(), "no depth image topic (sensor_msgs/Image 16UC1, mono16 or 32FC1)" +
                                            (all.empty() ? std::string(": the bag has no image topic")
                                                         : "; its image topics: " + all + " (Bag.DepthTopic)"));
      }
    }
    streams.depth_encoding = require_image_topic(streams.depth_topic, "Bag.DepthTopic", kDepthEncodings);
    if (config.colour_topic == "none") {
    } else if (!config.colour_topic.empty()) {
      streams.colour_topic = config.colour_topic;
    } else {
      streams.colour_topic = the_one_topic(images, kColourEncodings, "colour", "Bag.ColourTopic", file);
    }
    if (!streams.colour_topic.empty())
      streams.colour_encoding = require_image_topic(streams.colour_topic, "Bag.ColourTopic", kColourNamed);

    // The depth camera: the bag's camera_info, else camera.json (set by discovery), else the default.
    const std::string depth_info =
        !config.depth_info_topic.empty() ? config.depth_info_topic : find_info_topic(streams.depth_topic, topics);
    const std::string file_name = file.filename().string();
    if (!depth_info.empty()) {
      const auto info = first_message<sensor_msgs::CameraInfo>(bag, depth_info, file);
      if (!info) throw InputError(file.string(), "Bag.DepthInfoTopic " + depth_info + ": no such topic or no messages");
      const double scale = s.camera.depth_scale;
      s.camera = camera_of(*info, depth_info, file);
      s.camera.depth_scale = scale;
      s.camera_origin = CameraOrigin::kRecording;
      s.camera_source = "camera_info topic " + depth_info + " of " + file_name;
    }
    // 16-bit depth units: the item, the recording's RealSense option, else REP 118's millimetres.
    if (streams.depth_encoding != "32FC1") {
      if (config.depth_scale > 0.0) {
        s.camera.depth_scale = config.depth_scale;
      } else if (const auto units = realsense_depth_units(bag, streams.depth_topic, topics, file)) {
        s.camera.depth_scale = *units;
      } else if (s.camera_origin != CameraOrigin::kFile) {
        s.camera.depth_scale = 0.001;
      }
    }

    // The colour camera: the bag's camera_info and RealSense extrinsics, else camera.json's.
    if (!streams.colour_topic.empty()) {
      const std::string colour_info =
          !config.colour_info_topic.empty() ? config.colour_info_topic : find_info_topic(streams.colour_topic, topics);
      const auto depth_pose = realsense_pose(bag, streams.depth_topic, topics, file);
      const auto colour_pose = realsense_pose(bag, streams.colour_topic, topics, file);
      if (!colour_info.empty() && depth_pose && colour_pose) {
        const auto info = first_message<sensor_msgs::CameraInfo>(bag, colour_info, file);
        if (!info)
          throw InputError(file.string(), "Bag.ColourInfoTopic " + colour_info + ": no such topic or no messages");
        if (depth_pose->reference != colour_pose->reference)
          throw InputError(file.string(), "the depth and colour extrinsics refer to different streams (tf/" +
                                              depth_pose->reference + " and tf/" + colour_pose->reference + ")");
        ColourCamera cc;
        cc.intrinsics = camera_of(*info, colour_info, file);
        // reference -> depth and reference -> colour give depth -> colour.
        cc.rotation = colour_pose->rotation * depth_pose->rotation.transpose();
        cc.translation = colour_pose->translation - cc.rotation * depth_pose->translation;
        try {
          cc.validate();
        } catch (const std::invalid_argument& e) {
          throw InputError(file.string(), "topic " + colour_info + " with the tf topics: " + e.what());
        }
        s.colour_camera = cc;
        if (s.camera_origin == CameraOrigin::kRecording) s.camera_source += ", colour camera " + colour_info;
      }
    } else {
      s.colour_camera.reset();
    }
    // camera.json stays an input only while something of it is used.
    if (s.camera_origin == CameraOrigin::kRecording && !s.camera_file.empty() && !s.colour_camera)
      s.camera_file.clear();

    // The acquisitions.
    const std::vector<std::int64_t> depth = times_of(bag, streams.depth_topic);
    if (depth.empty()) throw InputError(file.string(), "Bag.DepthTopic " + streams.depth_topic + ": no messages");
    std::vector<std::vector<std::int64_t>> groups;
    if (config.grouping == BagGrouping::marker) {
      const auto t = topics.find(config.marker_topic);
      if (t == topics.end())
        throw InputError(file.string(), "Bag.MarkerTopic " + config.marker_topic + ": no such topic in the bag");
      const std::vector<std::int64_t> markers = times_of(bag, config.marker_topic);
      std::size_t i = 0;
      for (std::size_t m = 0; m < markers.size(); ++m) {
        const std::int64_t end = m + 1 < markers.size() ? markers[m + 1] : std::numeric_limits<std::int64_t>::max();
        while (i < depth.size() && depth[i] < markers[m]) ++i;
        std::vector<std::int64_t> g;
        for (; i < depth.size() && depth[i] < end; ++i) g.push_back(depth[i]);
        if (g.empty())
          throw InputError(file.string(), "Bag.MarkerTopic " + config.marker_topic + ": the marker at " +
                                              time_text(markers[m]) + " is followed by no depth image on " +
                                              streams.depth_topic + " before the next marker");
        groups.push_back(std::move(g));
      }
      if (groups.empty()) throw InputError(file.string(), "Bag.MarkerTopic " + config.marker_topic + ": no messages");
    } else {
      const auto gap = static_cast<std::int64_t>(std::llround(config.pause * 1e9));
      for (std::size_t i = 0; i < depth.size(); ++i) {
        if (i == 0 || depth[i] - depth[i - 1] >= gap) groups.emplace_back();
        groups.back().push_back(depth[i]);
      }
    }
    const std::vector<std::int64_t> colour =
        streams.colour_topic.empty() ? std::vector<std::int64_t>{} : times_of(bag, streams.colour_topic);
    if (!streams.colour_topic.empty() && colour.empty())
      throw InputError(file.string(), "Bag.ColourTopic " + streams.colour_topic + ": no messages");
    s.frames.clear();
    for (std::size_t k = 0; k < groups.size(); ++k) {
      std::vector<std::int64_t>& g = groups[k];
      if (config.burst_frames > 0 && g.size() > static_cast<std::size_t>(config.burst_frames))
        g.resize(static_cast<std::size_t>(config.burst_frames));
      FrameFiles f;
      f.stem = stem_of(k, groups.size());
      f.depth = file;
      BagBurst b;
      b.depth_ns = g;
      if (!colour.empty()) {
        // The colour image nearest the burst's middle, within half a second of the burst.
        const std::int64_t mid = g.front() + (g.back() - g.front()) / 2;
        const auto it = std::lower_bound(colour.begin(), colour.end(), mid);
        std::int64_t best = it == colour.end() ? colour.back() : *it;
        if (it != colour.begin() && (it == colour.end() || mid - *(it - 1) <= *it - mid)) best = *(it - 1);
        const std::int64_t reach = (g.back() - g.front()) / 2 + 500000000;
        if (std::llabs(best - mid) > reach)
          throw InputError(file.string(), "acquisition " + f.stem + " (depth images at " + time_text(g.front()) +
                                              " to " + time_text(g.back()) + "): no colour image on " +
                                              streams.colour_topic + " within 0.5 s of it");
        b.colour_ns = best;
      }
      f.bag = std::move(b);
      s.frames.push_back(std::move(f));
    }
    s.form = SequenceForm::kBag;
    s.bag = streams;
  } catch (const rosbag::BagException& e) {
    throw InputError(file.string(), std::string("cannot read the ROS bag: ") + e.what());
  }
}

/// An image message within Input.MaxPixels and Input.MaxImageMiB, before it is converted.
void check_budget(const sensor_msgs::Image& im, std::size_t bytes_per_pixel, const InputConfig& input,
                  const std::string& where) {
  const auto pixels = static_cast<long long>(im.width) * im.height;
  if (pixels > input.max_pixels)
    throw std::runtime_error(where + ": image of " + std::to_string(im.width) + "x" + std::to_string(im.height) +
                             " = " + std::to_string(pixels) + " pixels exceeds Input.MaxPixels = " +
                             std::to_string(input.max_pixels) + " (raise it with --set)");
  const long long bytes = pixels * static_cast<long long>(bytes_per_pixel);
  if (bytes > (static_cast<long long>(input.max_image_mib) << 20))
    throw std::runtime_error(where + ": the " + std::to_string(im.width) + "x" + std::to_string(im.height) +
                             " image takes " + std::to_string((bytes + (1 << 20) - 1) >> 20) +
                             " MiB, more than Input.MaxImageMiB = " + std::to_string(input.max_image_mib));
}

BagFrame read_frame(const SequenceSource& s, std::size_t index, const InputConfig& input) {
  if (!s.bag || index >= s.frames.size() || !s.frames[index].bag)
    throw std::logic_error("read_bag_frame: not a scanned bag frame");
  const BagStreams& streams = *s.bag;
  const FrameFiles& f = s.frames[index];
  const BagBurst& b = *f.bag;
  const fs::path& file = f.depth;
  rosbag::Bag bag;
  open_bag(bag, file);
  BagFrame out;
  try {
    rosbag::View view(bag, rosbag::TopicQuery(streams.depth_topic), ros_time(b.depth_ns.front()),
                      ros_time(b.depth_ns.back()));
    std::size_t next = 0;
    for (const rosbag::MessageInstance& m : view) {
      if (next >= b.depth_ns.size()) break;
      const auto t = static_cast<std::int64_t>(m.getTime().toNSec());
      if (t != b.depth_ns[next]) continue;
      const std::string where = "topic " + streams.depth_topic + " at " + time_text(t);
      const auto im = m.instantiate<sensor_msgs::Image>();
      if (!im) throw InputError(file.string(), where + ": not a sensor_msgs/Image");
      try {
        check_budget(*im, sizeof(float), input, where);
        out.depth.push_back(depth_of(*im, s.camera.depth_scale, where));
      } catch (const std::runtime_error& e) {
        throw InputError(file.string(), e.what());
      }
      if (!out.depth.back().same_size(out.depth.front()))
        throw InputError(file.string(), where + ": size " + std::to_string(im->width) + "x" +
                                            std::to_string(im->height) + " differs from the burst's first image");
      ++next;
    }
    if (out.depth.size() != b.depth_ns.size())
      throw InputError(file.string(), "acquisition " + f.stem + ": " + std::to_string(out.depth.size()) + " of its " +
                                          std::to_string(b.depth_ns.size()) + " depth images found (the bag changed?)");
    if (b.colour_ns) {
      rosbag::View cv(bag, rosbag::TopicQuery(streams.colour_topic), ros_time(*b.colour_ns), ros_time(*b.colour_ns));
      for (const rosbag::MessageInstance& m : cv) {
        const std::string where = "topic " + streams.colour_topic + " at " + time_text(*b.colour_ns);
        const auto im = m.instantiate<sensor_msgs::Image>();
        if (!im) throw InputError(file.string(), where + ": not a sensor_msgs/Image");
        try {
          check_budget(*im, 3, input, where);
          out.colour = colour_of(*im, where);
        } catch (const std::runtime_error& e) {
          throw InputError(file.string(), e.what());
        }
        break;
      }
      if (out.colour.empty())
        throw InputError(file.string(), "acquisition " + f.stem + ": its colour image at " + time_text(*b.colour_ns) +
                                            " is gone (the bag changed?)");
    }
  } catch (const rosbag::BagException& e) {
    throw InputError(file.string(), std::string("cannot read the ROS bag: ") + e.what());
  }
  return out;
}

/// rosbag_storage is not safe to use from several threads at once, even on
/// separate rosbag::Bag objects: each Bag loads and unloads its encryption
/// plugin through class_loader's process-wide registry, and concurrent loads
/// lose the plugin's factory ("Could not create object of class type
/// rosbag::NoEncryptor") or crash. Frames are loaded in parallel, so every call
/// of the module holds this lock: bag reading is serial, the labelling of the
/// frames read stays parallel. The one piece of process-wide state in
/// gtbuild's code, and it guards a library's own.
std::mutex rosbag_mutex;

template <class F>
BagCallStatus call(BagCallError& error, const F& f) noexcept {
  try {
    const std::lock_guard<std::mutex> lock(rosbag_mutex);
    f();
    return BagCallStatus::kOk;
  } catch (const InputError& e) {
    error = {e.file(), e.reason()};
    return BagCallStatus::kInputError;
  } catch (const std::exception& e) {
    error = {"", e.what()};
  } catch (...) {
    error = {"", "an unknown exception"};
  }
  return BagCallStatus::kFailed;
}

BagCallStatus scan(const fs::path& file, const BagConfig& config, SequenceSource& sequence, BagCallError& error) {
  return call(error, [&] { scan_bag_file(file, config, sequence); });
}

BagCallStatus read(const SequenceSource& sequence, std::size_t index, const InputConfig& input, BagFrame& frame,
                   BagCallError& error) {
  return call(error, [&] { frame = read_frame(sequence, index, input); });
}

constexpr BagModule kModule{bag_module_abi(), &scan, &read};

}  // namespace

}  // namespace gtbuild

extern "C" __attribute__((visibility("default"))) const gtbuild::BagModule* gtbuild_bag_module_v1() {
  return &gtbuild::kModule;
}
