// The labelled triangle mesh of one frame (issue 7): the organized depth as a
// mesh with vertex colour and label, written as binary PLY.
//
// PLY is a plain container (an ASCII header that declares elements and typed
// properties, then the records): PCL's PolygonMesh writer drops every vertex
// field it does not know (such as `label`), so the few lines of writer are
// ours; tests read the files back with PCL's PLYReader.
#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
#include <vector>

#include "gtbuild/core/camera.hpp"
#include "gtbuild/core/image.hpp"
#include "gtbuild/io/files.hpp"

namespace gtbuild {

/// A triangle mesh of an organized depth image. Vertices are the defined
/// pixels (depth > 0) in row-major order; faces index them.
struct LabelledMesh {
  struct Vertex {
    float x = 0, y = 0, z = 0;  ///< camera coordinates [m]
    Rgb colour;
    std::uint32_t label = 0;  ///< S_k of the pixel (0 none, 1 background, k object)
  };
  std::vector<Vertex> vertices;
  std::vector<std::array<std::int32_t, 3>> faces;  ///< vertex indices, counter-clockwise seen from the camera
};

/// Two triangles per 2x2 block of pixels a=(u,v), b=(u+1,v), c=(u,v+1),
/// d=(u+1,v+1), split along the b-c diagonal: (a, c, b) and (b, c, d). A
/// triangle is kept when its three pixels are defined and their depths differ
/// by at most `max_depth_jump` [m] (max - min). Colour from `rgb` (grey 128
/// when empty), label from `labels` (0 when empty). Throws
/// std::invalid_argument for images of different sizes or max_depth_jump <= 0.
LabelledMesh mesh_from_depth(const DepthImage& depth, const RgbImage& rgb, const LabelImage& labels,
                             const CameraIntrinsics& camera, double max_depth_jump);

/// Binary little-endian PLY: vertex (float x y z, uchar red green blue,
/// uint label), face (list uchar int vertex_indices).
Bytes encode_ply(const LabelledMesh& mesh);

/// mesh_from_depth + encode_ply, written atomically (write_file_atomic).
void write_labelled_ply(const std::filesystem::path& file, const DepthImage& depth, const RgbImage& rgb,
                        const LabelImage& labels, const CameraIntrinsics& camera, double max_depth_jump);

}  // namespace gtbuild
