// COCO's compressed RLE strings (pycocotools maskApi rleToString /
// rleFrString): the run lengths of a mask (edits.hpp mask_runs(): column-major,
// starting with a run of 0s) as text. Each count (from the fourth on, its
// difference to the count two places before) is written as 5-bit groups,
// least significant first, each as the character 48 + group, with 0x20 set
// while more groups follow; the last group's bit 0x10 is the sign.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace gtbuild {

/// The compressed "counts" string of run lengths.
std::string rle_to_string(const std::vector<std::uint32_t>& counts);

/// The run lengths of a compressed "counts" string. Throws
/// std::invalid_argument naming the character and the reason for a character
/// outside '0'..'o', a string that ends inside a count, or a count that is
/// negative or above 2^32 - 1.
std::vector<std::uint32_t> rle_from_string(const std::string& text);

}  // namespace gtbuild
