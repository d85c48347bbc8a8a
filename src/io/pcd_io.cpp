// PCL's PCD reader; the only io unit that sees PCL headers.
#include "gtbuild/pcd_io.hpp"

#include <pcl/PCLPointCloud2.h>
#include <pcl/common/io.h>
#include <pcl/console/print.h>
#include <pcl/conversions.h>
#include <pcl/io/pcd_io.h>
#include <pcl/point_types.h>

#include <Eigen/Dense>
#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <fstream>
#include <limits>
#include <locale>
#include <sstream>
#include <string_view>
#include <vector>

#include "gtbuild/errors.hpp"
#include "gtbuild/image_io.hpp"

namespace gtbuild {
namespace {

bool has_field(const pcl::PCLPointCloud2& c, const std::string& name) {
  for (const auto& f : c.fields)
    if (f.name == name) return true;
  return false;
}

/// A binary_compressed body starts with its compressed and uncompressed sizes
/// (two little-endian uint32). PCL 1.13 resizes the cloud to the stated
/// uncompressed size and then unpacks WIDTH x HEIGHT points from a buffer of
/// it: a smaller size is read past that buffer (valgrind; docs/fuzzing.md).
/// So the stated size must be the header's, and the compressed bytes must be
/// in the file. `in` is the header's stream, read on from `body`.
void check_compressed_sizes(std::ifstream& in, const std::string& name, std::streamoff body, std::uintmax_t file_size,
                            unsigned long long expected) {
  auto fail = [&](const std::string& why) {
    return InputError(name, "not a readable PCD file (bad binary_compressed data): " + why);
  };
  if (body < 0 || static_cast<std::uintmax_t>(body) + 8 > file_size)
    throw fail("no compressed and uncompressed sizes after the DATA line");
  in.clear();  // the header loop may have read to the end
  in.seekg(body);
  unsigned char prefix[8] = {};
  if (!in.read(reinterpret_cast<char*>(prefix), 8))
    throw fail("no compressed and uncompressed sizes after the DATA line");
  auto le32 = [&](int at) {
    return static_cast<unsigned long long>(prefix[at]) | (static_cast<unsigned long long>(prefix[at + 1]) << 8) |
           (static_cast<unsigned long long>(prefix[at + 2]) << 16) |
           (static_cast<unsigned long long>(prefix[at + 3]) << 24);
  };
  const unsigned long long compressed = le32(0), uncompressed = le32(4);
  if (uncompressed != expected)
    throw fail("the data unpacks to " + std::to_string(uncompressed) + " bytes, the header's points need " +
               std::to_string(expected));
  if (compressed > file_size - static_cast<std::uintmax_t>(body) - 8)
    throw fail(std::to_string(compressed) + " compressed bytes, more than the file holds");
}

/// Validates a PCD header before PCL sees the file. PCL 1.13's readHeader
/// matches keywords by prefix, accepts them repeated and in any order, reads on
/// past DATA, and allocates POINTS x point size bytes as soon as it meets
/// POINTS; fuzzing found headers that make it allocate gigabytes, leave
/// row_step inconsistent with point_step, or trip a heap error inside PCL's
/// ASCII reader. So the header must be the one the PCD format defines: each
/// keyword once, in the order FIELDS SIZE TYPE COUNT WIDTH HEIGHT VIEWPOINT
/// POINTS DATA (VERSION first), and declare no more points than the file can
/// hold.
void check_header(const std::filesystem::path& file, const std::string& name) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw InputError(name, "cannot open PCD file");
  std::error_code ec;
  const auto file_size = std::filesystem::file_size(file, ec);
  if (ec) throw InputError(name, "cannot stat PCD file: " + ec.message());
  auto fail = [&](const std::string& why) { return InputError(name, "not a readable PCD file (bad header): " + why); };

  static constexpr std::array<const char*, 10> kKeywords = {"VERSION", "FIELDS", "SIZE",      "TYPE",   "COUNT",
                                                            "WIDTH",   "HEIGHT", "VIEWPOINT", "POINTS", "DATA"};
  auto rank_of = [](const std::string& word) -> int {
    if (word == "COLUMNS") return 1;  // the old name of FIELDS
    for (std::size_t i = 0; i < kKeywords.size(); ++i)
      if (word == kKeywords[i]) return static_cast<int>(i);
    return -1;
  };
  auto pcl_would_take = [](const std::string& word) {  // PCL's prefix match
    for (const char* k : kKeywords)
      if (word.rfind(k, 0) == 0) return true;
    return word.rfind("COLUMNS", 0) == 0;
  };
  unsigned long long points = 0;
  std::vector<unsigned long long> sizes, counts;
  std::size_t fields = 0;
  bool compressed = false;
  int last_rank = -1;
  std::streamoff body = -1;  // where the data starts: after the DATA line (PCL's data_idx)
  std::string line;
  for (std::size_t line_no = 1; std::getline(in, line); ++line_no) {
    std::istringstream tokens(line);
    tokens.imbue(std::locale::classic());
    std::string keyword, token;
    if (!(tokens >> keyword) || keyword[0] == '#') continue;  // empty line, comment
    const int rank = rank_of(keyword);
    const std::string where = "line " + std::to_string(line_no) + " ('" + keyword + "')";
    if (rank < 0) {
      if (pcl_would_take(keyword)) throw fail(where + ": not a PCD keyword");
      break;  // the data
    }
    if (rank == last_rank) throw fail(where + ": keyword repeated");
    if (rank < last_rank)
      throw fail(where + ": out of order (VERSION FIELDS SIZE TYPE COUNT WIDTH HEIGHT VIEWPOINT POINTS DATA)");
    last_rank = rank;
    auto numbers = [&](std::vector<unsigned long long>& into) {
      while (tokens >> token) {
        unsigned long long v = 0;
        const auto [end, err] = std::from_chars(token.data(), token.data() + token.size(), v);
        if (err != std::errc() || end != token.data() + token.size())
          throw fail(where + ": '" + token + "' is not a non-negative integer");
        into.push_back(v);
      }
    };
    const std::string_view word = kKeywords[static_cast<std::size_t>(rank)];
    if (word == "FIELDS") {
      while (tokens >> token) ++fields;
    } else if (word == "SIZE") {
      numbers(sizes);
    } else if (word == "COUNT") {
      numbers(counts);
    } else if (word == "POINTS") {
      std::vector<unsigned long long> n;
      numbers(n);
      if (n.size() != 1) throw fail(where + ": needs one number");
      points = n[0];
    } else if (word == "DATA") {
      compressed = tokens >> token && token == "binary_compressed";
      body = in.tellg();
    }
  }
  if (last_rank != static_cast<int>(kKeywords.size()) - 1) throw fail("no DATA line");
  if ((!sizes.empty() && sizes.size() != fields) || (!counts.empty() && counts.size() != fields))
    throw fail("SIZE and COUNT need one value per field of FIELDS (" + std::to_string(fields) + ")");
  unsigned long long point_size = 0;
  for (std::size_t i = 0; i < fields; ++i) {
    const unsigned long long size = sizes.empty() ? 4 : sizes[i], count = counts.empty() ? 1 : counts[i];
    if (size == 0 || count == 0)  // PCL drops such a field but keeps the offsets of the others (fuzz finding)
      throw fail("field " + std::to_string(i + 1) + " has SIZE or COUNT 0");
    if (size > 8 || count > 65536 || (point_size += size * count) > 65536)
      throw fail("a point larger than 64 KiB (SIZE x COUNT)");
  }
  if (points > static_cast<unsigned long long>(kMaxImagePixels))
    throw fail(std::to_string(points) + " POINTS, more than the size limit");
  // Binary data holds the point bytes themselves, ASCII at least two
  // characters per value of up to 8 bytes, and LZF (binary_compressed) expands
  // by less than 100x.
  const unsigned long long expansion = compressed ? 128 : 8;
  if (points * point_size > expansion * file_size + 4096)
    throw fail(std::to_string(points) + " POINTS of " + std::to_string(point_size) + " bytes, more than a file of " +
               std::to_string(file_size) + " bytes can hold");
  if (compressed) check_compressed_sizes(in, name, body, file_size, points * point_size);
}

/// Fit x/z = (u - cx)/fx and y/z = (v - cy)/fy by least squares over the
/// defined points. Returns nothing when too few points or the fit is poor.
std::optional<CameraIntrinsics> fit_intrinsics(const pcl::PointCloud<pcl::PointXYZ>& cloud) {
  Eigen::Matrix2d au = Eigen::Matrix2d::Zero(), av = Eigen::Matrix2d::Zero();
  Eigen::Vector2d bu = Eigen::Vector2d::Zero(), bv = Eigen::Vector2d::Zero();
  std::size_t n = 0;
  for (std::uint32_t v = 0; v < cloud.height; ++v) {
    for (std::uint32_t u = 0; u < cloud.width; ++u) {
      const auto& p = cloud.at(u, v);
      if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z) || p.z <= 0.0f) continue;
      const double x = p.x / p.z, y = p.y / p.z;
      const Eigen::Vector2d ru(u, 1.0), rv(v, 1.0);
      au += ru * ru.transpose();
      bu += ru * x;
      av += rv * rv.transpose();
      bv += rv * y;
      ++n;
    }
  }
  if (n < 100) return std::nullopt;
  const Eigen::Vector2d su = au.ldlt().solve(bu), sv = av.ldlt().solve(bv);  // x/z = a·u + b
  if (!(su[0] > 0.0) || !(sv[0] > 0.0)) return std::nullopt;
  CameraIntrinsics c;
  c.fx = 1.0 / su[0];
  c.cx = -su[1] * c.fx;
  c.fy = 1.0 / sv[0];
  c.cy = -sv[1] * c.fy;
  c.depth_scale = 0.001;
  if (!std::isfinite(c.fx) || !std::isfinite(c.fy) || !std::isfinite(c.cx) || !std::isfinite(c.cy)) return std::nullopt;
  return c;
}

}  // namespace

PcdFrame read_organized_pcd(const std::filesystem::path& file) {
  const std::string name = file.string();
  pcl::PCLPointCloud2 blob;
  pcl::PCDReader reader;
  // Check the header first: size limits before PCL allocates the points.
  check_header(file, name);
  {
    pcl::PCLPointCloud2 header;
    Eigen::Vector4f origin;
    Eigen::Quaternionf orientation;
    int version = 0, type = 0;
    unsigned int offset = 0;
    int read = -1;
    try {
      read = reader.readHeader(name, header, origin, orientation, version, type, offset);
    } catch (const std::exception& e) {  // PCL's parser throws std::out_of_range on a short header line
      throw InputError(name, std::string("not a readable PCD file (bad header): ") + e.what());
    }
    if (read != 0) throw InputError(name, "not a readable PCD file (bad header)");
    if (header.height <= 1)
      throw InputError(name, "PCD cloud is not organized (height " + std::to_string(header.height) + ")");
    if (header.width > static_cast<std::uint32_t>(kMaxImageSide) ||
        header.height > static_cast<std::uint32_t>(kMaxImageSide) ||
        static_cast<long long>(header.width) * header.height > kMaxImagePixels)
      throw InputError(name, "PCD cloud of " + std::to_string(header.width) + "x" + std::to_string(header.height) +
                                 " points exceeds the size limit");
    if (!has_field(header, "x") || !has_field(header, "y") || !has_field(header, "z"))
      throw InputError(name, "PCD cloud has no x y z fields");
  }
  try {
    if (reader.read(name, blob) != 0) throw InputError(name, "cannot read PCD data (corrupt or truncated)");
  } catch (const pcl::PCLException& e) {
    throw InputError(name, std::string("cannot read PCD data: ") + e.what());
  } catch (const std::exception& e) {
    throw InputError(name, std::string("cannot read PCD data: ") + e.what());
  }
  if (blob.width == 0 || blob.height <= 1)
    throw InputError(name, "PCD cloud of " + std::to_string(blob.width) + "x" + std::to_string(blob.height) +
                               " points is empty or not organized (WIDTH and HEIGHT)");
  // PCL addresses rows by row_step, which it computes at the WIDTH line: a
  // header that redefined FIELDS or COUNT after WIDTH would leave it
  // inconsistent with point_step (check_header rejects such headers; this is
  // the second line of defence).
  if (blob.width * static_cast<std::size_t>(blob.height) * blob.point_step > blob.data.size() ||
      blob.row_step != blob.width * static_cast<std::size_t>(blob.point_step) ||
      blob.row_step * static_cast<std::size_t>(blob.height) > blob.data.size())
    throw InputError(name, "PCD data shorter than its header says");
  for (const pcl::PCLPointField& f : blob.fields) {
    const std::size_t size =
        pcl::getFieldSize(f.datatype) * static_cast<std::size_t>(std::max<std::uint32_t>(f.count, 1));
    if (size == 0 || f.offset + size > blob.point_step)
      throw InputError(name, "PCD field '" + f.name + "' does not fit in a point (SIZE, TYPE, COUNT)");
  }

  PcdFrame out;
  pcl::PointCloud<pcl::PointXYZ> xyz;
  pcl::fromPCLPointCloud2(blob, xyz);
  const int w = static_cast<int>(xyz.width), h = static_cast<int>(xyz.height);
  out.depth = DepthImage(w, h, 0.0f);
  for (int v = 0; v < h; ++v)
    for (int u = 0; u < w; ++u) {
      const float z = xyz.at(u, v).z;
      out.depth(u, v) = (std::isfinite(z) && z > 0.0f) ? z : 0.0f;
    }
  if (has_field(blob, "rgb") || has_field(blob, "rgba")) {
    pcl::PointCloud<pcl::PointXYZRGBA> colour;
    pcl::fromPCLPointCloud2(blob, colour);
    out.rgb = RgbImage(w, h);
    for (int v = 0; v < h; ++v)
      for (int u = 0; u < w; ++u) {
        const auto& p = colour.at(u, v);
        out.rgb(u, v) = {p.r, p.g, p.b};
      }
  }
  out.fitted = fit_intrinsics(xyz);
  return out;
}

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
  if (writer.writeBinaryCompressed(tmp.string(), cloud) != 0)
    throw std::runtime_error(file.string() + ": cannot write PCD");
  std::filesystem::rename(tmp, file, ec);
  if (ec) throw std::runtime_error(file.string() + ": cannot rename into place: " + ec.message());
}

void quiet_pcl_console() { pcl::console::setVerbosityLevel(pcl::console::L_ALWAYS); }

}  // namespace gtbuild
