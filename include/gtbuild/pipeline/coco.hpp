// COCO instance annotations of a built corpus (issue 7): one image per frame,
// one annotation per object per frame with its mask in COCO's compressed RLE.
//
// COCO's RLE (pycocotools maskApi): the mask of an image of height h and
// width w is read in column-major order (pixel (u, v) at position u·h + v);
// `counts` are the lengths of the alternating runs of 0s and 1s, starting with
// a run of 0s (of length 0 when the first pixel is set). The "counts" string
// compresses them: each count (from the fourth on, its difference to the
// count two places before) is written as 5-bit groups, least significant
// first, each as the character 48 + group, with 0x20 set while more groups
// follow; the last group's bit 0x10 is the sign.
#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "gtbuild/core/amodal.hpp"
#include "gtbuild/core/config.hpp"
#include "gtbuild/core/image.hpp"
#include "gtbuild/io/rle.hpp"  // rle_to_string

namespace gtbuild {

struct BuildResult;
struct BuildOptions;
struct SequenceResult;

/// The mask of one object (label >= 2) in one label image.
struct ObjectMask {
  std::uint16_t label = 0;
  std::int64_t area = 0;                ///< pixels
  std::array<int, 4> bbox{0, 0, 0, 0};  ///< x, y, width, height [px]: the pixels' extent
  std::vector<std::uint32_t> counts;    ///< COCO RLE run lengths (column-major)
};

/// The masks of every object label >= 2 present in `labels`, by label, in one
/// column-major pass. Labels 0 and 1 (none, background) are not objects.
std::vector<ObjectMask> object_masks(const LabelImage& labels);


/// The COCO RLE mask of a binary mask held in its box, in an image of width × height.
ObjectMask region_rle(std::uint16_t label, const RegionMask& mask, int width, int height);

/// An object's amodal mask in one frame (amodal.hpp), as written to coco.json.
struct AmodalAnnotation {
  std::uint16_t label = 0;
  ObjectMask mask;              ///< RLE, area and box of the amodal mask
  double occlusion_rate = 0.0;  ///< |A \ V| / |A|
};

/// One frame of a sequence's coco.json.
struct CocoFrame {
  std::string stem;
  std::uint16_t index = 0;               ///< k
  std::string rgb_file;                  ///< the rgb image (empty: none), relative to `rgb_root`
  std::string rgb_root = "sequence";     ///< "sequence" (the sequence's input directory) | "output" (its output)
  std::string depth_file;                ///< the depth image the labels were computed from, relative to depth_root
  std::string depth_root = "sequence";   ///< "sequence" | "output"
  double depth_scale = 0.001;            ///< metres per unit of depth_file (1 for a .pcd: metres)
  std::vector<ObjectMask> masks;         ///< object_masks of its label image
  std::vector<AmodalAnnotation> amodal;  ///< by label, the same objects as `masks`
};

/// OUT/<sequence>/coco.json: the sequence's frames as images (ids 1..n in
/// frame order), one annotation per object mask (ids in order), categories
/// from the sequence's set_class edits (sorted by name, then "object" for
/// objects without a class). Image "file_name": the rgb image relative to the
/// sequence's input directory ("file_root": "sequence") or, when no input
/// file holds the frame's colour as labelled (the OCID layout's copy, colour
/// registered to the depth, a bag's colour), the build's rgb/<stem>.png
/// ("file_root": "output"), else the overlay
/// (when `output.overlay`), else the label image, relative to the directory
/// of this file ("file_root": "output"); "depth_file_name" likewise
/// ("depth_file_root"), with "depth_scale" and the sequence's "intrinsics".
/// Annotations carry the visible mask ("segmentation") and, from
/// CocoFrame::amodal, "amodal_segmentation", "amodal_area", "amodal_bbox" and
/// "occlusion_rate".
std::string sequence_coco_json(const SequenceResult& sequence, const std::vector<CocoFrame>& frames,
                               const OutputConfig& output);

/// What a coco.json written by sequence_coco_json or corpus_coco_json
/// annotates: "sequence <id>" or "corpus"; "" when the file is missing or not
/// such a file. Reads only the head of the file.
std::string coco_scope(const std::filesystem::path& file);

/// OUT/coco.json: the coco.json files of the complete sequences of `result`
/// (read from options.out/<id>/), in id order, renumbered: image and
/// annotation ids 1.., categories the union of the sequences' names (sorted).
/// "file_name" relative to the dataset root ("file_root": "dataset") or to
/// OUT ("file_root": "output"). Throws InputError naming a sequence's
/// coco.json that is missing or unreadable.
std::string corpus_coco_json(const BuildResult& result, const BuildOptions& options);

}  // namespace gtbuild
