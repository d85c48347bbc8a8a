// Clustering only where it matters for the vote (SPEC §3 step 3): a cluster can
// vote only if it holds a changed pixel, so a method may cluster just the
// changed region plus a margin (FrameView::roi) and leave the rest of the frame
// as one cluster that never votes.
#pragma once

#include "gtbuild/core/changes.hpp"
#include "gtbuild/core/config.hpp"
#include "gtbuild/core/image.hpp"

namespace gtbuild {

/// The pixels that count as changed in the vote (kChanged, and kNewlyDefined
/// when GT.NewlyDefinedAsChanged), dilated by `margin` px (a (2m+1)² square).
/// Throws std::invalid_argument for a negative margin.
Mask vote_roi(const Changes& changes, const LabelConfig& config, int margin);

/// Certificate of an exact roi vote, for methods whose clusters are the
/// connected components of a symmetric relation between neighbouring pixels
/// computed from data that does not depend on the roi (`pixel`, and
/// `multimodal` with Multimodal.Compare = border). True when every pixel that
/// counts as changed lies in `roi` and no pixel of the voted object (the vote on
/// the roi clustering, before the component filter) is 8-adjacent to a valid
/// pixel outside `roi`. Then the whole-frame clustering gives the same vote:
/// clusters not touching the roi border are identical in both; a whole-frame
/// cluster that reaches outside is the union of roi fragments that did not vote
/// and of unchanged pixels, so its share of changed pixels is below α_GT too.
/// When false, cluster the whole frame.
bool roi_vote_certain(const Mask& object, const Changes& changes, const LabelConfig& config, const Mask& roi);

}  // namespace gtbuild
