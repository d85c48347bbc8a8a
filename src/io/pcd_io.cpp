// The labelled cloud output: gtbuild's own writer of the file PCL's
// PCDWriter::writeBinaryCompressed makes for a pcl::PointCloud<PointXYZRGBL>
// (the same header, field layout and LZF codec; only the compressor's choice
// of back references may differ, which any LZF decoder reads alike).
// tests/io/test_pcd_writer.cpp reads the files back with PCL's reader and
// compares them with PCL's writer. Not linking libpcl_io keeps VTK and ~150
// other shared libraries out of the process (docs/performance.md, "Start-up").
//
// binary_compressed: the header, then two little-endian uint32 (compressed
// and uncompressed size), then the LZF-compressed body, whose points are
// stored field by field ("structure of arrays"): all x, all y, all z, all
// rgba, all labels.
#include <lzf.h>

#include <cstring>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include "gtbuild/io/files.hpp"
#include "gtbuild/io/pcd_io.hpp"

#include "gtbuild/config/errors.hpp"

namespace gtbuild {

namespace {
void put_le32(Bytes& out, std::size_t at, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) out[at + static_cast<std::size_t>(i)] = static_cast<unsigned char>(v >> (8 * i));
}
}  // namespace

void write_labelled_pcd(const std::filesystem::path& file, const DepthImage& depth, const RgbImage& rgb,
                        const LabelImage& labels, const CameraIntrinsics& camera) {
  const int w = depth.width(), h = depth.height();
  if ((!rgb.empty() && !rgb.same_size(depth)) || (!labels.empty() && !labels.same_size(depth)))
    throw std::invalid_argument("write_labelled_pcd: image sizes differ");
  const std::size_t n = depth.size();
  constexpr std::size_t kFields = 5;  // x y z rgba label, 4 bytes each
  if (n == 0 || n > std::numeric_limits<std::uint32_t>::max() / (4 * kFields))
    throw std::runtime_error(file.string() + ": cannot write PCD: " + std::to_string(n) + " points");
  // The body, field by field. Undefined points are quiet NaN in x, y and z
  // (the bits PCL writes for std::numeric_limits<float>::quiet_NaN()).
  std::vector<float> body(n * kFields);
  float* xs = body.data();
  float* ys = xs + n;
  float* zs = ys + n;
  auto* rgba = reinterpret_cast<unsigned char*>(zs + n);
  auto* label = reinterpret_cast<unsigned char*>(zs + 2 * n);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  for (int v = 0; v < h; ++v) {
    const float* d = depth.row(v);
    const Rgb* c = rgb.empty() ? nullptr : rgb.row(v);
    const std::uint16_t* l = labels.empty() ? nullptr : labels.row(v);
    for (int u = 0; u < w; ++u) {
      const std::size_t i = static_cast<std::size_t>(v) * static_cast<std::size_t>(w) + static_cast<std::size_t>(u);
      const float z = d[u];
      if (z > 0.0f) {
        const Eigen::Vector3f q = camera.unproject(u, v, z);
        xs[i] = q.x();
        ys[i] = q.y();
        zs[i] = q.z();
      } else {
        xs[i] = ys[i] = zs[i] = nan;
      }
      const Rgb col = c ? c[u] : Rgb{128, 128, 128};
      const std::uint32_t packed = (0xFFu << 24) | (std::uint32_t{col.r} << 16) | (std::uint32_t{col.g} << 8) | col.b;
      const std::uint32_t lab = l ? l[u] : 0u;
      std::memcpy(rgba + 4 * i, &packed, 4);  // little-endian, as PCL writes on x86
      std::memcpy(label + 4 * i, &lab, 4);
    }
  }
  const std::string header =
      "# .PCD v0.7 - Point Cloud Data file format\nVERSION 0.7\nFIELDS x y z rgba label\n"
      "SIZE 4 4 4 4 4\nTYPE F F F U U\nCOUNT 1 1 1 1 1\nWIDTH " +
      std::to_string(w) + "\nHEIGHT " + std::to_string(h) + "\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS " + std::to_string(n) +
      "\nDATA binary_compressed\n";
  const auto raw = static_cast<unsigned int>(body.size() * sizeof(float));
  // LZF grows incompressible data by at most 1 byte in 32 (a literal run's length byte).
  Bytes out(header.size() + 8 + raw + raw / 32 + 64);
  std::memcpy(out.data(), header.data(), header.size());
  const unsigned int packed = lzf_compress(body.data(), raw, out.data() + header.size() + 8,
                                           static_cast<unsigned int>(out.size() - header.size() - 8));
  if (packed == 0) throw std::runtime_error(file.string() + ": cannot write PCD: LZF compression failed");
  put_le32(out, header.size(), packed);
  put_le32(out, header.size() + 4, raw);
  out.resize(header.size() + 8 + packed);

  // In a staged sequence directory, synced as a whole before it is committed (files.hpp).
  write_file_atomic(file, out, Sync::writeback);
}

}  // namespace gtbuild
