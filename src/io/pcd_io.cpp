// The labelled cloud output through PCL's PCD writer; the only io unit that
// sees PCL's point-cloud headers. Reading is gtbuild's own (pcd_read.cpp).
#include <pcl/console/print.h>
#include <pcl/io/pcd_io.h>
#include <pcl/point_types.h>

#include <limits>
#include <stdexcept>

#include "gtbuild/pcd_io.hpp"

#include "gtbuild/errors.hpp"

namespace gtbuild {

void write_labelled_pcd(const std::filesystem::path& file, const DepthImage& depth, const RgbImage& rgb,
                        const LabelImage& labels, const CameraIntrinsics& camera) {
  const int w = depth.width(), h = depth.height();
  if ((!rgb.empty() && !rgb.same_size(depth)) || (!labels.empty() && !labels.same_size(depth)))
    throw std::invalid_argument("write_labelled_pcd: image sizes differ");
  pcl::PointCloud<pcl::PointXYZRGBL> cloud(static_cast<std::uint32_t>(w), static_cast<std::uint32_t>(h));
  cloud.is_dense = false;
  const float nan = std::numeric_limits<float>::quiet_NaN();
  for (int v = 0; v < h; ++v)
    for (int u = 0; u < w; ++u) {
      pcl::PointXYZRGBL& p = cloud.at(u, v);
      const float z = depth(u, v);
      if (z > 0.0f) {
        const Eigen::Vector3f q = camera.unproject(u, v, z);
        p.x = q.x();
        p.y = q.y();
        p.z = q.z();
      } else {
        p.x = p.y = p.z = nan;
      }
      const Rgb c = rgb.empty() ? Rgb{128, 128, 128} : rgb(u, v);
      p.r = c.r;
      p.g = c.g;
      p.b = c.b;
      p.a = 255;
      p.label = labels.empty() ? 0u : labels(u, v);
    }
  std::error_code ec;
  std::filesystem::create_directories(file.parent_path(), ec);
  const std::filesystem::path tmp = file.parent_path() / (".tmp." + file.filename().string());
  pcl::PCDWriter writer;
  // PCL reports no reason: a write that fails here is the machine's (disk full).
  if (writer.writeBinaryCompressed(tmp.string(), cloud) != 0) {
    std::filesystem::remove(tmp, ec);
    throw OutputError(file.string(), "cannot write PCD");
  }
  std::filesystem::rename(tmp, file, ec);
  if (ec) throw OutputError(file.string(), "cannot rename into place: " + ec.message());
}

void quiet_pcl_console() { pcl::console::setVerbosityLevel(pcl::console::L_ALWAYS); }

}  // namespace gtbuild
