// Pieces of gtbuild eval kept apart from evaluate.cpp (not installed): the
// unseen-object segmentation metrics, predictions trees and amodal masks
// (issue 20), with their JSON and table output.
#pragma once

#include <nlohmann/json.hpp>

#include <filesystem>
#include <string>
#include <vector>

#include "gtbuild/pipeline/evaluate.hpp"

namespace gtbuild::eval_detail {

using json = nlohmann::ordered_json;

/// A predicted instance map in the label encoding of the reference: objects
/// matched (with some overlap) to a reference object take its label, the other
/// predicted objects labels from 65535 down (spurious), everything below
/// `first_object` the background (1).
LabelImage matched_prediction(const LabelImage& prediction, const SegmentationMetrics& metrics,
                              std::uint16_t first_object);

/// The amodal masks of the instances of `frame` (index k): the reference's
/// REF_AMODAL/<stem>/<label>.png against LABELS_AMODAL/<stem>/<label>.png
/// (a missing prediction is an empty mask), on the pixels where `reference`
/// (the visible labels, after d_max) is not 0. Instances without a reference
/// amodal mask are skipped. Throws InputError naming a file.
std::vector<AmodalInstance> evaluate_amodal(const FrameEval& frame, const LabelImage& reference,
                                            const std::filesystem::path& reference_amodal,
                                            const std::filesystem::path& labels_amodal);

json segmentation_totals_json(const SegmentationTotals& t);
json segmentation_frame_json(const SegmentationMetrics& m);
json segmentation_config_json(const SegmentationMetricsConfig& c);
json amodal_breakdown_json(const AmodalBreakdown& b);
json amodal_instance_json(const AmodalInstance& i);

/// The table lines of the segmentation and amodal figures (corpus and sequences).
std::string segmentation_table(const EvalResult& r);

}  // namespace gtbuild::eval_detail
