#include "gtbuild/io/ply_io.hpp"

#include <algorithm>
#include <cstring>
#include <stdexcept>
#include <string>

namespace gtbuild {
namespace {

constexpr std::size_t kVertexBytes = 3 * 4 + 3 + 4;  // x y z, red green blue, label
constexpr std::size_t kFaceBytes = 1 + 3 * 4;        // count, three indices

/// Little-endian writes into a pre-sized buffer (the file format's byte order, whatever the host's).
class LeWriter {
 public:
  explicit LeWriter(std::uint8_t* out) : p_(out) {}
  void u8(std::uint8_t v) { *p_++ = v; }
  void u32(std::uint32_t v) {
    for (int i = 0; i < 4; ++i) *p_++ = static_cast<std::uint8_t>(v >> (8 * i));
  }
  void i32(std::int32_t v) { u32(static_cast<std::uint32_t>(v)); }
  void f32(float v) {
    std::uint32_t bits;
    std::memcpy(&bits, &v, sizeof bits);
    u32(bits);
  }
  std::uint8_t* position() const { return p_; }

 private:
  std::uint8_t* p_;
};

bool within(float a, float b, float c, float jump) { return std::max({a, b, c}) - std::min({a, b, c}) <= jump; }

}  // namespace

LabelledMesh mesh_from_depth(const DepthImage& depth, const RgbImage& rgb, const LabelImage& labels,
                             const CameraIntrinsics& camera, double max_depth_jump) {
  if (!rgb.empty()) require_same_size(depth, rgb, "mesh_from_depth (rgb)");
  if (!labels.empty()) require_same_size(depth, labels, "mesh_from_depth (labels)");
  if (!(max_depth_jump > 0.0)) throw std::invalid_argument("mesh_from_depth: max_depth_jump must be > 0");
  const int w = depth.width(), h = depth.height();
  LabelledMesh mesh;
  Image<std::int32_t> index(w, h, -1);
  std::size_t defined = 0;
  for (std::size_t i = 0; i < depth.size(); ++i) defined += depth[i] > 0.0f;
  mesh.vertices.reserve(defined);
  for (int v = 0; v < h; ++v) {
    const float* z = depth.row(v);
    std::int32_t* idx = index.row(v);
    for (int u = 0; u < w; ++u) {
      if (!(z[u] > 0.0f)) continue;
      const Eigen::Vector3f p = camera.unproject(u, v, z[u]);
      LabelledMesh::Vertex vx;
      vx.x = p.x();
      vx.y = p.y();
      vx.z = p.z();
      vx.colour = rgb.empty() ? Rgb{128, 128, 128} : rgb(u, v);
      vx.label = labels.empty() ? 0u : labels(u, v);
      idx[u] = static_cast<std::int32_t>(mesh.vertices.size());
      mesh.vertices.push_back(vx);
    }
  }
  const float jump = static_cast<float>(max_depth_jump);
  mesh.faces.reserve(2 * defined);
  for (int v = 0; v + 1 < h; ++v) {
    const float* z0 = depth.row(v);
    const float* z1 = depth.row(v + 1);
    const std::int32_t* i0 = index.row(v);
    const std::int32_t* i1 = index.row(v + 1);
    for (int u = 0; u + 1 < w; ++u) {
      const std::int32_t a = i0[u], b = i0[u + 1], c = i1[u], d = i1[u + 1];
      if (b < 0 || c < 0) continue;  // both triangles use the b-c diagonal
      if (a >= 0 && within(z0[u], z1[u], z0[u + 1], jump)) mesh.faces.push_back({a, c, b});
      if (d >= 0 && within(z0[u + 1], z1[u], z1[u + 1], jump)) mesh.faces.push_back({b, c, d});
    }
  }
  return mesh;
}

Bytes encode_ply(const LabelledMesh& mesh) {
  const std::string header =
      "ply\n"
      "format binary_little_endian 1.0\n"
      "comment gtbuild labelled mesh: camera coordinates [m], label = S_k "
      "(0 none, 1 background, k >= 2 object placed before frame k)\n"
      "element vertex " +
      std::to_string(mesh.vertices.size()) +
      "\n"
      "property float x\n"
      "property float y\n"
      "property float z\n"
      "property uchar red\n"
      "property uchar green\n"
      "property uchar blue\n"
      "property uint label\n"
      "element face " +
      std::to_string(mesh.faces.size()) +
      "\n"
      "property list uchar int vertex_indices\n"
      "end_header\n";
  Bytes out(header.size() + kVertexBytes * mesh.vertices.size() + kFaceBytes * mesh.faces.size());
  std::memcpy(out.data(), header.data(), header.size());
  LeWriter wr(out.data() + header.size());
  for (const LabelledMesh::Vertex& v : mesh.vertices) {
    wr.f32(v.x);
    wr.f32(v.y);
    wr.f32(v.z);
    wr.u8(v.colour.r);
    wr.u8(v.colour.g);
    wr.u8(v.colour.b);
    wr.u32(v.label);
  }
  for (const auto& f : mesh.faces) {
    wr.u8(3);
    wr.i32(f[0]);
    wr.i32(f[1]);
    wr.i32(f[2]);
  }
  if (wr.position() != out.data() + out.size()) throw std::logic_error("encode_ply: size mismatch");
  return out;
}

void write_labelled_ply(const std::filesystem::path& file, const DepthImage& depth, const RgbImage& rgb,
                        const LabelImage& labels, const CameraIntrinsics& camera, double max_depth_jump) {
  // Inside a sequence's staging directory, made durable with it (sync_tree).
  write_file_atomic(file, encode_ply(mesh_from_depth(depth, rgb, labels, camera, max_depth_jump)), Sync::writeback);
}

}  // namespace gtbuild
