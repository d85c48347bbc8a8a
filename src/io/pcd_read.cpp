// The organized-PCD input form (SPEC §1): gtbuild's own reader.
//
// PCL 1.13's PCDReader is not safe on hostile files: fuzzing found it
// allocating what the header claims (gigabytes), misreading repeated or
// reordered keywords, reading past its buffer on short binary_compressed
// bodies, and an unexplained heap corruption in long runs (docs/fuzzing.md).
// Our input is narrow - an organized cloud with float x y z and an optional
// rgb/rgba field - so this file reads it itself: a strict header, then the
// body (ascii, binary or binary_compressed) with every size checked before it
// is used. The LZF decompressor is liblzf's (lzf_decompress, built with
// CHECK_INPUT: it checks its input and output bounds), the codec PCL's
// binary_compressed uses. tests/io/test_pcd_reader.cpp checks the reader
// against PCL's on clouds PCL wrote.
#include <lzf.h>

#include <Eigen/Dense>
#include <algorithm>
#include <array>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstring>
#include <fstream>
#include <locale>
#include <new>
#include <optional>
#include <sstream>
#include <string_view>
#include <type_traits>
#include <vector>

#include "gtbuild/config/errors.hpp"
#include "gtbuild/io/image_io.hpp"
#include "gtbuild/io/pcd_io.hpp"

namespace gtbuild {
namespace {

constexpr std::size_t kMaxHeaderLine = 64 * 1024;             ///< longer lines are not a PCD header [bytes]
constexpr std::size_t kMaxPointSize = 64 * 1024;              ///< SIZE x COUNT summed over the fields [bytes]
constexpr std::uintmax_t kMaxBody = std::uintmax_t{1} << 30;  ///< binary data of one frame, as it unpacks [bytes]
constexpr std::size_t kQuoted = 40;                           ///< characters of a file's text quoted in an error

/// Text of the file for an error message: at most kQuoted characters.
std::string excerpt(std::string_view text) {
  return text.size() <= kQuoted ? std::string(text) : std::string(text.substr(0, kQuoted)) + "...";
}

struct PcdField {
  std::string name;
  char type = 'F';           ///< F (float), U (unsigned), I (signed)
  std::size_t size = 4;      ///< bytes per element
  std::size_t count = 1;     ///< elements
  std::size_t offset = 0;    ///< in a binary point [bytes]
  std::size_t elements = 0;  ///< elements before this field in an ascii line
  std::size_t bytes() const { return size * count; }
};

enum class PcdData { ascii, binary, binary_compressed };

struct PcdHeader {
  std::vector<PcdField> fields;
  std::size_t point_size = 0;  ///< bytes of one point (binary layout)
  std::size_t elements = 0;    ///< values of one point (ascii layout)
  std::size_t width = 0, height = 1;
  std::size_t points = 0;  ///< width x height
  PcdData data = PcdData::ascii;
  std::uintmax_t body_size = 0;                ///< bytes from where the data starts to the end of the file
  std::array<int, 4> kept = {-1, -1, -1, -1};  ///< indices in fields of x, y, z and the first rgb/rgba (-1: none)

  const PcdField* field(int k) const { return kept[k] < 0 ? nullptr : &fields[static_cast<std::size_t>(kept[k])]; }
  const PcdField* x() const { return field(0); }
  const PcdField* y() const { return field(1); }
  const PcdField* z() const { return field(2); }
  const PcdField* colour() const { return field(3); }
  /// Bytes of the points in the binary layouts (as binary_compressed unpacks).
  std::uintmax_t binary_size() const { return std::uintmax_t{points} * point_size; }
};

enum class Line { read, end, too_long };

/// One line of at most `max` bytes, without its '\n'.
Line read_line(std::istream& in, std::string& line, std::size_t max) {
  line.clear();
  std::streambuf* buf = in.rdbuf();
  for (;;) {
    const int c = buf->sbumpc();
    if (c == std::char_traits<char>::eof()) return line.empty() ? Line::end : Line::read;
    if (c == '\n') return Line::read;
    if (line.size() == max) return Line::too_long;
    line.push_back(static_cast<char>(c));
  }
}

/// A whole token as a number of type T (from_chars: no leading '+', no spaces).
template <class T>
bool parse_number(std::string_view t, T& value) {
  if (std::is_floating_point_v<T> && t.size() > 1 && t[0] == '+') t.remove_prefix(1);
  const auto [end, err] = std::from_chars(t.data(), t.data() + t.size(), value);
  return err == std::errc() && end == t.data() + t.size();
}

/// Reads and validates the header: each keyword once, in the order the PCD
/// format defines (VERSION FIELDS SIZE TYPE COUNT WIDTH HEIGHT VIEWPOINT
/// POINTS DATA), integer values, a field layout that fits, an organized cloud
/// within the image size limits, float x y z. The body readers check the
/// file's size against the points before they allocate.
PcdHeader read_header(std::istream& in, const std::string& name, std::uintmax_t file_size) {
  auto fail = [&](const std::string& why) { return InputError(name, "not a readable PCD file (bad header): " + why); };
  static constexpr std::array<const char*, 10> kKeywords = {"VERSION", "FIELDS", "SIZE",      "TYPE",   "COUNT",
                                                            "WIDTH",   "HEIGHT", "VIEWPOINT", "POINTS", "DATA"};
  auto rank_of = [](const std::string& word) -> int {
    if (word == "COLUMNS") return 1;  // the old name of FIELDS
    for (std::size_t i = 0; i < kKeywords.size(); ++i)
      if (word == kKeywords[i]) return static_cast<int>(i);
    return -1;
  };
  PcdHeader h;
  std::vector<std::size_t> sizes, counts;
  std::vector<char> types;
  std::optional<std::size_t> points;
  bool has_width = false;
  int last_rank = -1;
  std::string line;
  const int data_rank = static_cast<int>(kKeywords.size()) - 1;
  for (std::size_t line_no = 1; last_rank != data_rank; ++line_no) {
    const Line got = read_line(in, line, kMaxHeaderLine);
    if (got == Line::end) break;
    if (got == Line::too_long) throw fail("line " + std::to_string(line_no) + " is longer than 64 KiB");
    std::istringstream tokens(line);
    tokens.imbue(std::locale::classic());
    std::string keyword, token;
    if (!(tokens >> keyword) || keyword[0] == '#') continue;  // empty line, comment
    const std::string where = "line " + std::to_string(line_no) + " ('" + excerpt(keyword) + "')";
    const int rank = rank_of(keyword);
    if (rank < 0) throw fail(where + ": not a PCD keyword");
    if (rank == last_rank) throw fail(where + ": keyword repeated");
    if (rank < last_rank)
      throw fail(where + ": out of order (VERSION FIELDS SIZE TYPE COUNT WIDTH HEIGHT VIEWPOINT POINTS DATA)");
    last_rank = rank;
    auto numbers = [&](std::vector<std::size_t>& into) {
      while (tokens >> token) {
        std::uint64_t v = 0;  // the limits on sizes are checked below, on the whole header
        if (!parse_number(token, v)) throw fail(where + ": '" + excerpt(token) + "' is not a non-negative integer");
        into.push_back(static_cast<std::size_t>(v));
      }
    };
    auto one_number = [&] {
      std::vector<std::size_t> n;
      numbers(n);
      if (n.size() != 1) throw fail(where + ": needs one number");
      return n[0];
    };
    const std::string_view word = kKeywords[static_cast<std::size_t>(rank)];
    if (word == "FIELDS") {
      while (tokens >> token) h.fields.push_back({token});
    } else if (word == "SIZE") {
      numbers(sizes);
    } else if (word == "TYPE") {
      while (tokens >> token) {
        if (token != "F" && token != "U" && token != "I")
          throw fail(where + ": '" + excerpt(token) + "' is not F, U or I");
        types.push_back(token[0]);
      }
    } else if (word == "COUNT") {
      numbers(counts);
    } else if (word == "WIDTH") {
      h.width = one_number();
      has_width = true;
    } else if (word == "HEIGHT") {
      h.height = one_number();
    } else if (word == "POINTS") {
      points = one_number();
    } else if (word == "DATA") {
      tokens >> token;
      if (token == "ascii")
        h.data = PcdData::ascii;
      else if (token == "binary")
        h.data = PcdData::binary;
      else if (token == "binary_compressed")
        h.data = PcdData::binary_compressed;
      else
        throw fail(where + ": '" + excerpt(token) + "' is not ascii, binary or binary_compressed");
    }
  }
  if (last_rank != data_rank) throw fail("no DATA line");
  const std::streamoff body = in.tellg();
  if (body < 0 || static_cast<std::uintmax_t>(body) > file_size) throw fail("the file changed while it was read");
  h.body_size = file_size - static_cast<std::uintmax_t>(body);
  if (h.fields.empty()) throw fail("no FIELDS");
  if ((!sizes.empty() && sizes.size() != h.fields.size()) || (!types.empty() && types.size() != h.fields.size()) ||
      (!counts.empty() && counts.size() != h.fields.size()))
    throw fail("SIZE, TYPE and COUNT need one value per field of FIELDS (" + std::to_string(h.fields.size()) + ")");
  for (std::size_t i = 0; i < h.fields.size(); ++i) {
    PcdField& f = h.fields[i];
    const std::string which = "field " + std::to_string(i + 1) + " ('" + excerpt(f.name) + "')";
    if (!sizes.empty()) f.size = sizes[i];
    if (!types.empty()) f.type = types[i];
    if (!counts.empty()) f.count = counts[i];
    if (f.count == 0) throw fail(which + " has COUNT 0");
    const bool size_ok =
        f.type == 'F' ? (f.size == 4 || f.size == 8) : (f.size == 1 || f.size == 2 || f.size == 4 || f.size == 8);
    if (!size_ok) throw fail(which + ": TYPE " + f.type + " with SIZE " + std::to_string(f.size));
    if (f.count > kMaxPointSize || h.point_size + f.bytes() > kMaxPointSize)
      throw fail("a point larger than 64 KiB (SIZE x COUNT)");
    f.offset = h.point_size;
    f.elements = h.elements;
    h.point_size += f.bytes();
    h.elements += f.count;
  }
  if (!has_width) throw fail("no WIDTH");
  if (h.height <= 1) throw InputError(name, "PCD cloud is not organized (height " + std::to_string(h.height) + ")");
  if (h.width == 0 || h.width > static_cast<std::size_t>(kMaxImageSide) ||
      h.height > static_cast<std::size_t>(kMaxImageSide) ||
      static_cast<long long>(h.width * h.height) > kMaxImagePixels)
    throw InputError(name, "PCD cloud of " + std::to_string(h.width) + "x" + std::to_string(h.height) +
                               " points exceeds the size limit");
  h.points = h.width * h.height;
  if (points && *points != h.points)
    throw fail("POINTS " + std::to_string(*points) + " is not WIDTH x HEIGHT (" + std::to_string(h.points) + ")");
  for (const PcdField& f : h.fields) {
    const int k = f.name == "x"                           ? 0
                  : f.name == "y"                         ? 1
                  : f.name == "z"                         ? 2
                  : (f.name == "rgb" || f.name == "rgba") ? 3
                                                          : -1;
    if (k >= 0 && h.kept[k] < 0) h.kept[k] = static_cast<int>(&f - h.fields.data());
  }
  if (!h.x() || !h.y() || !h.z()) throw InputError(name, "PCD cloud has no x y z fields");
  for (const PcdField* f : {h.x(), h.y(), h.z()})
    if (f->type != 'F' || f->count != 1)
      throw InputError(name, "PCD field '" + excerpt(f->name) + "' is not one float (TYPE F, COUNT 1)");
  if (h.colour() && (h.colour()->size != 4 || h.colour()->count != 1))
    throw InputError(name, "PCD field '" + excerpt(h.colour()->name) + "' is not a packed colour (SIZE 4, COUNT 1)");
  // Binary data is held whole while it is read (LZF cannot be unpacked in
  // parts); ascii keeps 16 bytes per point, at most 1 GiB at the size limit.
  if (h.data != PcdData::ascii && h.binary_size() > kMaxBody)
    throw InputError(name,
                     "PCD data of " + std::to_string(h.binary_size()) + " bytes exceeds the limit of 1 GiB per frame");
  return h;
}

/// Where each point's value of a field lies in a decoded body.
struct FieldView {
  const unsigned char* base = nullptr;
  std::size_t stride = 0;  ///< bytes from one point to the next
  std::size_t size = 4;    ///< a float's bytes: 4 or 8 (a colour: 4)

  float as_float(std::size_t i) const {
    const unsigned char* p = base + i * stride;
    if (size == 8) {
      double d;
      std::memcpy(&d, p, 8);
      return static_cast<float>(d);
    }
    float f;
    std::memcpy(&f, p, 4);
    return f;
  }
  std::uint32_t as_u32(std::size_t i) const {
    std::uint32_t v;
    std::memcpy(&v, base + i * stride, 4);
    return v;
  }
};

InputError data_error(const std::string& name, const std::string& why) {
  return InputError(name, "cannot read PCD data (corrupt or truncated): " + why);
}

/// binary: the points one after the other, point_size bytes each.
std::vector<unsigned char> read_binary(std::istream& in, const PcdHeader& h, const std::string& name) {
  const std::uintmax_t need = h.binary_size(), held = h.body_size;
  if (held < need)  // before anything is allocated
    throw data_error(name, "the binary data holds " + std::to_string(held) + " of the " + std::to_string(need) +
                               " bytes of the points");
  std::vector<unsigned char> body(need);
  in.read(reinterpret_cast<char*>(body.data()), static_cast<std::streamsize>(body.size()));
  if (static_cast<std::size_t>(in.gcount()) != body.size())
    throw data_error(name, "the binary data holds " + std::to_string(in.gcount()) + " of the " +
                               std::to_string(body.size()) + " bytes of the points");
  return body;
}

/// binary_compressed: compressed and uncompressed sizes (little-endian
/// uint32), then LZF data that unpacks to the fields one after the other
/// (all x, then all y, ...).
std::vector<unsigned char> read_compressed(std::istream& in, const PcdHeader& h, const std::string& name) {
  auto fail = [&](const std::string& why) {
    return InputError(name, "not a readable PCD file (bad binary_compressed data): " + why);
  };
  unsigned char prefix[8] = {};
  if (!in.read(reinterpret_cast<char*>(prefix), 8))
    throw fail("no compressed and uncompressed sizes after the DATA line");
  auto le32 = [&](int at) {
    return std::uintmax_t{prefix[at]} | (std::uintmax_t{prefix[at + 1]} << 8) | (std::uintmax_t{prefix[at + 2]} << 16) |
           (std::uintmax_t{prefix[at + 3]} << 24);
  };
  const std::uintmax_t compressed = le32(0), uncompressed = le32(4), expected = h.binary_size();
  if (uncompressed != expected)
    throw fail("the data unpacks to " + std::to_string(uncompressed) + " bytes, the header's points need " +
               std::to_string(expected));
  const std::uintmax_t after_sizes = h.body_size - std::min<std::uintmax_t>(h.body_size, 8);
  if (compressed == 0) throw fail("no compressed bytes");  // also: lzf_decompress reads a byte of an empty input
  if (compressed > after_sizes) throw fail(std::to_string(compressed) + " compressed bytes, more than the file holds");
  // LZF expands by 88x at most (3 bytes of back reference for 264): refuse before allocating.
  if (expected > 100 * compressed)
    throw fail(std::to_string(compressed) + " compressed bytes cannot unpack to " + std::to_string(expected));
  std::vector<unsigned char> packed(compressed);
  if (!in.read(reinterpret_cast<char*>(packed.data()), static_cast<std::streamsize>(packed.size())))
    throw fail(std::to_string(compressed) + " compressed bytes, more than the file holds");
  std::vector<unsigned char> body(expected);
  const unsigned int got = lzf_decompress(packed.data(), static_cast<unsigned int>(packed.size()), body.data(),
                                          static_cast<unsigned int>(body.size()));
  if (got != expected) throw data_error(name, "the LZF data does not unpack to " + std::to_string(expected) + " bytes");
  return body;
}

/// The value of a packed colour token: PCL writes the integer; older writers
/// printed the float whose bits it is.
bool parse_colour(std::string_view t, const PcdField& f, std::uint32_t& bits) {
  if (parse_number(t, bits)) return true;
  if (f.type == 'I') {
    std::int32_t v = 0;
    if (!parse_number(t, v)) return false;
    std::memcpy(&bits, &v, 4);
    return true;
  }
  float v = 0.0f;
  if (f.type != 'F' || !parse_number(t, v)) return false;
  std::memcpy(&bits, &v, 4);
  return true;
}

/// A coordinate token ("nan" as PCL writes undefined points), rounded once
/// to float as PCL's reader rounds it (a double field: read as double, then
/// rounded to float; PCL would leave it 0).
bool parse_coordinate(std::string_view t, const PcdField& f, float& value) {
  if (f.size == 4) return parse_number(t, value);
  double v = 0.0;
  if (!parse_number(t, v)) return false;
  value = static_cast<float>(v);
  return true;
}

/// ascii: one point per line, its values separated by spaces. Keeps x y z (as
/// float) and the colour (4 bytes) of each point: kAsciiPoint bytes per point.
constexpr std::size_t kAsciiPoint = 16;
std::vector<unsigned char> read_ascii(std::istream& in, const PcdHeader& h, const std::string& name) {
  // A value takes a character and a separator at least: refuse before allocating.
  const std::uintmax_t values = std::uintmax_t{h.points} * h.elements, held = h.body_size;
  if (held + 1 < 2 * values)
    throw data_error(name, "the ascii data of " + std::to_string(held) + " bytes cannot hold " +
                               std::to_string(h.points) + " points of " + std::to_string(h.elements) + " values");
  std::vector<unsigned char> body(h.points * kAsciiPoint);
  const std::array<const PcdField*, 4> kept = {h.x(), h.y(), h.z(), h.colour()};
  const std::size_t max_line = 64 * (h.elements + 1);  // a value and its separator in 64 characters
  std::vector<std::string_view> tokens;
  std::string line;
  std::size_t point = 0, line_no = 0;
  auto where = [&] { return "point " + std::to_string(point + 1) + " (data line " + std::to_string(line_no) + ")"; };
  while (point < h.points) {
    ++line_no;
    const Line got = read_line(in, line, max_line);
    if (got == Line::end) break;
    if (got == Line::too_long) throw data_error(name, where() + " is longer than its values can be");
    tokens.clear();
    for (std::size_t i = 0; i < line.size();) {
      while (i < line.size() && std::isspace(static_cast<unsigned char>(line[i]))) ++i;
      const std::size_t start = i;
      while (i < line.size() && !std::isspace(static_cast<unsigned char>(line[i]))) ++i;
      if (i > start) tokens.emplace_back(line.data() + start, i - start);
    }
    if (tokens.empty()) continue;
    if (tokens.size() != h.elements)
      throw data_error(name, where() + " has " + std::to_string(tokens.size()) + " values, the fields need " +
                                 std::to_string(h.elements));
    for (std::size_t k = 0; k < kept.size(); ++k) {
      const PcdField* f = kept[k];
      if (!f) continue;
      const std::string_view t = tokens[f->elements];
      unsigned char* out = body.data() + point * kAsciiPoint + k * 4;
      std::uint32_t bits = 0;
      float value = 0.0f;
      const bool is_colour = k == 3;
      const bool ok = is_colour ? parse_colour(t, *f, bits) : parse_coordinate(t, *f, value);
      if (!ok)
        throw data_error(name, where() + ": '" + excerpt(t) + "' is not a value of field '" + excerpt(f->name) + "'");
      if (is_colour)
        std::memcpy(out, &bits, 4);
      else
        std::memcpy(out, &value, 4);
    }
    ++point;
  }
  if (point < h.points)
    throw data_error(
        name, "the ascii data holds " + std::to_string(point) + " of the " + std::to_string(h.points) + " points");
  return body;
}

/// Fit x/z = (u - cx)/fx and y/z = (v - cy)/fy by least squares over the
/// defined points. Returns nothing for fewer than 100 points or a fit that is
/// not a camera (a scale that is not positive or not finite).
std::optional<CameraIntrinsics> fit_intrinsics(const FieldView& x, const FieldView& y, const FieldView& z,
                                               std::size_t width, std::size_t height) {
  Eigen::Matrix2d au = Eigen::Matrix2d::Zero(), av = Eigen::Matrix2d::Zero();
  Eigen::Vector2d bu = Eigen::Vector2d::Zero(), bv = Eigen::Vector2d::Zero();
  std::size_t n = 0;
  for (std::size_t v = 0; v < height; ++v) {
    for (std::size_t u = 0; u < width; ++u) {
      const std::size_t i = v * width + u;
      const float px = x.as_float(i), py = y.as_float(i), pz = z.as_float(i);
      if (!std::isfinite(px) || !std::isfinite(py) || !std::isfinite(pz) || pz <= 0.0f) continue;
      const double xz = px / pz, yz = py / pz;
      const Eigen::Vector2d ru(static_cast<double>(u), 1.0), rv(static_cast<double>(v), 1.0);
      au += ru * ru.transpose();
      bu += ru * xz;
      av += rv * rv.transpose();
      bv += rv * yz;
      ++n;
    }
  }
  if (n < 100) return std::nullopt;
  const Eigen::Vector2d su = au.ldlt().solve(bu), sv = av.ldlt().solve(bv);  // x/z = a·u + b
  if (!(su[0] > 0.0) || !(sv[0] > 0.0)) return std::nullopt;
  CameraIntrinsics c;
  c.fx = 1.0 / su[0];
  c.cx = -su[1] * c.fx;
  c.fy = 1.0 / sv[0];
  c.cy = -sv[1] * c.fy;
  c.depth_scale = 0.001;
  if (!std::isfinite(c.fx) || !std::isfinite(c.fy) || !std::isfinite(c.cx) || !std::isfinite(c.cy)) return std::nullopt;
  try {
    c.validate();  // a fit outside the ranges of camera.json (degenerate points): none
  } catch (const std::invalid_argument&) {
    return std::nullopt;
  }
  return c;
}

/// The frame of the PCD file `name`, read from its start in `in`.
PcdFrame read_pcd(std::istream& in, const std::string& name, std::uintmax_t file_size, long long max_points) {
  const PcdHeader h = read_header(in, name, file_size);
  if (static_cast<long long>(h.points) > max_points)
    throw InputError(name, "PCD cloud of " + std::to_string(h.width) + "x" + std::to_string(h.height) + " = " +
                               std::to_string(h.points) + " points exceeds Input.MaxPixels = " +
                               std::to_string(max_points) + " (refused before its data is read)");

  std::vector<unsigned char> body;
  switch (h.data) {
    case PcdData::binary:
      body = read_binary(in, h, name);
      break;
    case PcdData::binary_compressed:
      body = read_compressed(in, h, name);
      break;
    case PcdData::ascii:
      body = read_ascii(in, h, name);
      break;
  }
  // Where x, y, z and the colour of each point are in the body.
  auto view = [&](int k) -> FieldView {
    const PcdField* f = h.field(k);
    if (!f) return {};
    switch (h.data) {
      case PcdData::binary:
        return {body.data() + f->offset, h.point_size, f->size};
      case PcdData::binary_compressed:  // field after field
        return {body.data() + h.points * f->offset, f->bytes(), f->size};
      case PcdData::ascii:  // read_ascii's 4 floats and colour
        break;
    }
    return {body.data() + 4 * static_cast<std::size_t>(k), kAsciiPoint, 4};
  };
  const FieldView x = view(0), y = view(1), z = view(2), colour = view(3);

  const int w = static_cast<int>(h.width), hh = static_cast<int>(h.height);
  PcdFrame out;
  out.depth = DepthImage(w, hh, 0.0f);
  for (std::size_t i = 0; i < h.points; ++i) {
    const float d = z.as_float(i);
    out.depth[i] = (std::isfinite(d) && d > 0.0f) ? d : 0.0f;
  }
  if (h.colour()) {
    out.rgb = RgbImage(w, hh);
    for (std::size_t i = 0; i < h.points; ++i) {
      const std::uint32_t c = colour.as_u32(i);  // PCL's packing: 0xAARRGGBB
      out.rgb[i] = {static_cast<std::uint8_t>(c >> 16), static_cast<std::uint8_t>(c >> 8),
                    static_cast<std::uint8_t>(c)};
    }
  }
  out.fitted = fit_intrinsics(x, y, z, h.width, h.height);
  return out;
}

}  // namespace

PcdFrame read_organized_pcd(const std::filesystem::path& file, long long max_points) {
  const std::string name = file.string();
  std::error_code ec;
  // A FIFO would block the open (the dataset's listing refuses them; this is a file replaced since).
  const std::filesystem::file_status status = std::filesystem::status(file, ec);
  if (ec) throw InputError(name, "cannot stat PCD file: " + ec.message());
  if (!std::filesystem::is_regular_file(status)) throw InputError(name, "not a regular file");
  std::ifstream in(file, std::ios::binary);
  if (!in) throw InputError(name, "cannot open PCD file");
  const std::uintmax_t file_size = std::filesystem::file_size(file, ec);
  if (ec) throw InputError(name, "cannot stat PCD file: " + ec.message());
  try {
    return read_pcd(in, name, file_size, max_points);
  } catch (const std::bad_alloc&) {  // the limits keep a frame below about 1 GiB; on a small machine even that can fail
    throw InputError(name, "not enough memory to read the PCD data");
  }
}

}  // namespace gtbuild
