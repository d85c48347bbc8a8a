// The OCID dataset layout (issue 20): what the public loaders of the field
// (UCN's OCIDObject, NVlabs/UnseenObjectClustering lib/datasets/ocid_object.py;
// the OCID dataset of Suchi et al. 2019) expect of a sequence:
//   <seq>/rgb/<stem>.png    8-bit colour (the loader lists frames by rgb/*.png)
//   <seq>/depth/<stem>.png  16-bit depth in millimetres
//   <seq>/label/<stem>.png  16-bit labels: 0 none, 1 background, in "table"
//                           scenes 2 the table, then the objects
//   <seq>/pcd/<stem>.pcd    organized XYZRGBA cloud (the loader's depth input)
// No file system here: encodings only (the pipeline writes them).
#pragma once

#include <string>

#include "gtbuild/core/camera.hpp"
#include "gtbuild/core/image.hpp"
#include "gtbuild/io/files.hpp"

namespace gtbuild {

/// Whether the OCID loaders treat a sequence as a table scene: UCN's
/// OCIDObject.__getitem__ maps label 2 to background when the label file's
/// path contains "table". Decided on the sequence path (its id).
bool ocid_table_scene(const std::string& sequence_id);

/// gtbuild labels (SPEC §3) -> OCID label values. 0 and 1 stay; objects keep
/// their label in other scenes; in table scenes object k is written k + 1, so
/// that label 2 (OCID's table, which gtbuild counts as background) is unused
/// and no object is dropped by the loaders. Throws std::invalid_argument when a
/// table scene has label 65535.
LabelImage to_ocid_labels(const LabelImage& labels, bool table_scene);

/// OCID label values -> gtbuild's: in table scenes 2 (the table) -> 1, k >= 3 -> k - 1.
void from_ocid_labels(LabelImage& labels, bool table_scene);

/// An organized cloud as PCL writes pcl::PointXYZRGBA in a binary PCD
/// ("FIELDS x y z rgba", rgba = a<<24 | r<<16 | g<<8 | b, 16 bytes a point, row
/// by row): `depth` back-projected with `camera` (CameraIntrinsics::unproject),
/// NaN where undefined; colour from `rgb` (grey 128 when empty), alpha 255.
Bytes encode_xyzrgba_pcd(const DepthImage& depth, const RgbImage& rgb, const CameraIntrinsics& camera);

}  // namespace gtbuild
