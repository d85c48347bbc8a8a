// The reference decoder of COCO's compressed RLE strings, written from the
// COCO specification (pycocotools maskApi rleFrString) separately from
// gtbuild's encoder and decoder (src/io/rle.cpp): the tests of both check
// against it.
#pragma once

#include <stdexcept>
#include <string>
#include <vector>

namespace gtbuild::test {

/// COCO "counts" string -> run lengths. Each count is a sequence of characters
/// c - 48 holding 5 bits each, least significant first; bit 0x20 says another
/// character follows; the last one's bit 0x10 is the sign. From the fourth
/// count on, the value is a difference to the count two places before.
inline std::vector<long long> decode_counts(const std::string& s) {
  std::vector<long long> counts;
  std::size_t p = 0;
  while (p < s.size()) {
    long long x = 0;
    int shift = 0;
    while (true) {
      if (p >= s.size()) throw std::runtime_error("truncated counts string");
      const int c = s[p++] - 48;
      if (c < 0 || c > 63) throw std::runtime_error("bad character in counts string");
      x |= static_cast<long long>(c & 0x1f) << shift;
      shift += 5;
      if (!(c & 0x20)) {
        if (c & 0x10) x -= 1LL << shift;  // sign-extend
        break;
      }
    }
    if (counts.size() > 2) x += counts[counts.size() - 2];
    counts.push_back(x);
  }
  return counts;
}

}  // namespace gtbuild::test
