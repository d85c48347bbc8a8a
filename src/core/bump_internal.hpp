// The bump search's reference (not installed): tests compare the pruned
// search of find_bumped_objects with it.
#pragma once

#include "gtbuild/core/bump.hpp"

namespace gtbuild {

/// find_bumped_objects() with every grid motion scored in full and the
/// projection rounded by std::lround: the plain form of the search, which the
/// pruned search must reproduce bit for bit.
BumpResult find_bumped_objects_reference(const BumpInputs& in, const LabelConfig& label_config,
                                         const BumpConfig& config);

}  // namespace gtbuild
