// Byte images read eight pixels at a time (not installed): the passes that act
// on a few flagged or set pixels of a frame (the vote, check_motion,
// doubtful_pixels, the bump search's counts, the refinement's bounding box)
// skip eight quiet pixels with one test.
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstring>

namespace gtbuild::bytes {

constexpr std::uint64_t kOnes = 0x0101010101010101ULL;  ///< 1 in every byte

/// Eight bytes from `p` as one word (any alignment).
inline std::uint64_t word(const std::uint8_t* p) {
  std::uint64_t w;
  std::memcpy(&w, p, sizeof w);
  return w;
}

/// Bit 0 of each byte = `flag` in that byte of `w` (`flag`: one bit; else the top bit).
constexpr std::uint64_t has(std::uint64_t w, std::uint8_t flag) {
  int b = 0;
  while (b < 7 && (1u << b) != flag) ++b;
  return (w >> b) & kOnes;
}

/// The bytes of `ones` (each 0 or 1) that are 1.
constexpr std::int64_t count(std::uint64_t ones) { return static_cast<std::int64_t>((ones * kOnes) >> 56); }

/// Index of the first non-zero byte of p[0, n), or n.
inline std::size_t first_nonzero(const std::uint8_t* p, std::size_t n) {
  std::size_t i = 0;
  while (i + 8 <= n && word(p + i) == 0) i += 8;
  while (i < n && p[i] == 0) ++i;
  return i;
}

/// Index of the last non-zero byte of p[0, n), or n when all are zero.
inline std::size_t last_nonzero(const std::uint8_t* p, std::size_t n) {
  std::size_t e = n;  // p[e, n) is zero
  while (e >= 8 && word(p + e - 8) == 0) e -= 8;
  while (e > 0 && p[e - 1] == 0) --e;
  return e == 0 ? n : e - 1;
}

}  // namespace gtbuild::bytes
