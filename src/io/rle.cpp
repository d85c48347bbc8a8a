#include "gtbuild/io/rle.hpp"

#include <stdexcept>

namespace gtbuild {

std::string rle_to_string(const std::vector<std::uint32_t>& counts) {
  std::string s;
  s.reserve(counts.size() * 2);
  for (std::size_t i = 0; i < counts.size(); ++i) {
    std::int64_t x = counts[i];
    if (i > 2) x -= static_cast<std::int64_t>(counts[i - 2]);
    bool more = true;
    while (more) {
      int c = static_cast<int>(x & 0x1f);
      x >>= 5;  // arithmetic: the sign is carried by bit 0x10 of the last group
      more = (c & 0x10) ? x != -1 : x != 0;
      if (more) c |= 0x20;
      s.push_back(static_cast<char>(c + 48));
    }
  }
  return s;
}

std::vector<std::uint32_t> rle_from_string(const std::string& text) {
  std::vector<std::uint32_t> counts;
  std::size_t p = 0;
  while (p < text.size()) {
    const std::size_t start = p;
    std::int64_t x = 0;
    int shift = 0;
    bool more = true;
    int c = 0;
    while (more) {
      if (p >= text.size())
        throw std::invalid_argument("RLE counts end inside the count that starts at character " +
                                    std::to_string(start));
      c = static_cast<unsigned char>(text[p]) - 48;
      if (c < 0 || c > 63)
        throw std::invalid_argument("RLE counts: character " + std::to_string(p) + " ('" + std::string(1, text[p]) +
                                    "') is not one of '0'..'o'");
      if (shift > 35)
        throw std::invalid_argument("RLE counts: the count that starts at character " + std::to_string(start) +
                                    " is too long");
      x |= static_cast<std::int64_t>(c & 0x1f) << shift;
      more = (c & 0x20) != 0;
      shift += 5;
      ++p;
    }
    if (c & 0x10) x -= std::int64_t{1} << shift;  // negative: sign-extend the last group
    if (counts.size() > 2) x += counts[counts.size() - 2];
    if (x < 0 || x > 0xFFFFFFFFLL)
      throw std::invalid_argument("RLE counts: count " + std::to_string(counts.size()) + " (at character " +
                                  std::to_string(start) + ") is " + std::to_string(x) + ", not a run length");
    counts.push_back(static_cast<std::uint32_t>(x));
  }
  return counts;
}

}  // namespace gtbuild
