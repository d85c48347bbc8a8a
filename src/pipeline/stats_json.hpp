// stats.json of a sequence, dataset_stats.json and frames.csv of a build (stats_json.cpp).
#pragma once

#include <nlohmann/json_fwd.hpp>

#include <string>

#include "gtbuild/pipeline/build.hpp"

namespace gtbuild {

std::string sequence_stats_json(const SequenceResult& result, const Config& config);
/// Inverse of sequence_stats_json for everything the corpus statistics use
/// (a skipped or merged sequence is aggregated from its stats.json). Throws
/// InputError(file).
SequenceResult parse_sequence_stats(const std::string& text, const std::string& file);
std::string dataset_stats_json(const BuildResult& result, const BuildOptions& options);
std::string frames_csv(const BuildResult& result);
/// A region as stats.json and review.json write it: bbox, pixels, area_m2, depth_m, nearest_m.
nlohmann::ordered_json region_json(const PixelRegion& r);

}  // namespace gtbuild
