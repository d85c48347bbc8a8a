// Factories of the clustering methods (private to the core).
#pragma once

#include <memory>

#include "gtbuild/core/clustering.hpp"

namespace gtbuild {

std::unique_ptr<Clusterer> make_pixel_clusterer();
std::unique_ptr<Clusterer> make_vccs_clusterer(const VccsConfig& config);
std::unique_ptr<Clusterer> make_planar_clusterer(const PlanarConfig& config, const NoiseConfig& noise);
std::unique_ptr<Clusterer> make_multimodal_clusterer(const MultimodalConfig& config, const NoiseConfig& noise);

}  // namespace gtbuild
