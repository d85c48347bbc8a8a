#include <cmath>
#include <cstring>
#include <limits>
#include <stdexcept>

#include "gtbuild/io/ocid.hpp"

namespace gtbuild {

bool ocid_table_scene(const std::string& sequence_id) { return sequence_id.find("table") != std::string::npos; }

LabelImage to_ocid_labels(const LabelImage& labels, bool table_scene) {
  LabelImage out = labels;
  if (!table_scene) return out;
  for (std::size_t i = 0; i < out.size(); ++i) {
    if (out[i] < 2) continue;
    if (out[i] == std::numeric_limits<std::uint16_t>::max())
      throw std::invalid_argument("to_ocid_labels: object label 65535 has no OCID value in a table scene");
    ++out[i];
  }
  return out;
}

void from_ocid_labels(LabelImage& labels, bool table_scene) {
  if (!table_scene) return;
  for (std::size_t i = 0; i < labels.size(); ++i) {
    if (labels[i] == 2)
      labels[i] = kLabelBackground;
    else if (labels[i] > 2)
      --labels[i];
  }
}

Bytes encode_xyzrgba_pcd(const DepthImage& depth, const RgbImage& rgb, const CameraIntrinsics& camera) {
  if (!rgb.empty() && !rgb.same_size(depth)) throw std::invalid_argument("encode_xyzrgba_pcd: image sizes differ");
  const int w = depth.width(), h = depth.height();
  const std::size_t n = depth.size();
  const std::string header =
      "# .PCD v0.7 - Point Cloud Data file format\nVERSION 0.7\nFIELDS x y z rgba\n"
      "SIZE 4 4 4 4\nTYPE F F F U\nCOUNT 1 1 1 1\nWIDTH " +
      std::to_string(w) + "\nHEIGHT " + std::to_string(h) + "\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS " + std::to_string(n) +
      "\nDATA binary\n";
  Bytes out(header.size() + 16 * n);
  std::memcpy(out.data(), header.data(), header.size());
  unsigned char* p = out.data() + header.size();
  const float nan = std::numeric_limits<float>::quiet_NaN();
  for (int v = 0; v < h; ++v)
    for (int u = 0; u < w; ++u, p += 16) {
      const float z = depth(u, v);
      float xyz[3] = {nan, nan, nan};
      if (z > 0.0f) {
        const Eigen::Vector3f q = camera.unproject(u, v, z);
        xyz[0] = q.x(), xyz[1] = q.y(), xyz[2] = q.z();
      }
      const Rgb c = rgb.empty() ? Rgb{128, 128, 128} : rgb(u, v);
      const std::uint32_t rgba =
          (std::uint32_t{255} << 24) | (std::uint32_t{c.r} << 16) | (std::uint32_t{c.g} << 8) | std::uint32_t{c.b};
      std::memcpy(p, xyz, 12);  // little-endian, as PCL writes on x86
      std::memcpy(p + 12, &rgba, 4);
    }
  return out;
}

}  // namespace gtbuild
