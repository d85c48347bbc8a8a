// The review queue of a build (review.cpp, docs/review.md): which frames to look at, and why.
#pragma once

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "gtbuild/core/components.hpp"
#include "gtbuild/core/edits.hpp"
#include "gtbuild/pipeline/build.hpp"

namespace gtbuild {

/// What became of one placed object (the per-object account).
struct ObjectAccount {
  std::uint16_t label = 0;        ///< k: placed before frame k
  std::string frame;              ///< the stem of frame k
  std::string status;             ///< found | corrected | merged | removed_by_edit | dropped | not_found
  std::string cause;              ///< dropped: max_dist | size | significance | motion; empty otherwise
  std::string reason;             ///< one sentence with the figures; empty when found
  PixelRegion region;             ///< found, corrected: its pixels in frame k; dropped: the dropped pixels
  std::uint16_t merged_into = 0;  ///< merged: the label it was merged into
  std::int32_t edits = 0;         ///< edits of frame k that changed pixels
};

/// One account per frame k >= 2 of a complete sequence, in frame order.
std::vector<ObjectAccount> object_account(const SequenceResult& sequence);

struct ReviewFigure {
  std::string name;
  double value = 0.0;
  bool integer = false;
};

/// One reason to look at a frame.
struct ReviewReason {
  std::string code;                   ///< the reason (docs/review.md lists them)
  double severity = 0.0;              ///< [0, 1]
  double weight = 0.0;                ///< its weight in the score
  std::string text;                   ///< one sentence with the figures
  std::vector<ReviewFigure> figures;  ///< the figures behind it
  std::string outline;                ///< what the regions are
  std::vector<PixelRegion> regions;   ///< the pixels it is about (bounding boxes)
};

struct ReviewEntry {
  std::string sequence, stem;
  std::uint16_t index = 0;
  int width = 0, height = 0;  ///< the frame's size
  double score = 0.0;         ///< Σ weight × severity over its reasons
  std::vector<ReviewReason> reasons;
};

struct ReviewQueue {
  std::vector<ReviewEntry> entries;  ///< highest score first (ties: sequence id, then frame index)
  std::int64_t frames = 0;           ///< frames of the complete sequences
  struct Sequence {
    std::string id;
    std::int64_t frames = 0, to_check = 0, placed = 0, found = 0;
    std::string failure;  ///< a failed sequence: why (nothing of it to check)
  };
  std::vector<Sequence> sequences;  ///< every sequence found, by id
  struct StaleEdit {
    std::string sequence, file, op, reason;
    std::size_t index = 0;
  };
  std::vector<StaleEdit> sequence_edits;  ///< stale edits of no frame (set_class)
};

/// The review queue of a build.
ReviewQueue review_queue(const BuildResult& result, const Config& config);
/// review.json (deterministic: no time, sorted). `overlays`: the entries name their overlay image.
std::string review_json(const ReviewQueue& queue, bool overlays);
/// The names and weights of the score's reasons, in the order of docs/review.md.
const std::vector<std::pair<std::string, double>>& review_weights();

}  // namespace gtbuild
