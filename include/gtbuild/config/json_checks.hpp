// Checks of JSON that gtbuild reads back (its own stats.json, coco.json,
// manifest.json, dataset_stats.json). Include only where nlohmann::json is
// used already.
#pragma once

#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdint>
#include <limits>
#include <string>
#include <utility>
#include <vector>

namespace gtbuild {

/// nlohmann's get<integer>() of a number no integer can hold is a
/// static_cast: undefined behaviour for a float beyond ±2^63 (fuzz finding:
/// an id of 92233720368547758087 in coco.json). No number in the files gtbuild
/// writes comes near that, so such a number anywhere makes the document
/// unreadable: throws nlohmann::json::out_of_range (406, as for 1e999) naming
/// the number's place (a JSON pointer).
namespace json_checks_detail {
template <class Json>
bool out_of_integer_range(const Json& j) {
  constexpr double kLimit = 9.2e18;  // just below 2^63
  return (j.is_number_float() && !(std::abs(j.template get<double>()) < kLimit)) ||
         (j.is_number_unsigned() &&
          j.template get<std::uint64_t>() > static_cast<std::uint64_t>(std::numeric_limits<std::int64_t>::max()));
}

/// The first number out of range (depth first, iterative: nesting depth is
/// the input's), and with `path` its JSON pointer; nullptr if none.
template <class Json>
const Json* find_out_of_range(const Json& doc, std::string* path) {
  struct Item {
    const Json* j;
    std::string at;  // filled only when a path is wanted (the error case)
  };
  std::vector<Item> todo{{&doc, ""}};
  while (!todo.empty()) {
    Item item = std::move(todo.back());
    todo.pop_back();
    const Json& j = *item.j;
    if (j.is_object()) {
      for (auto it = j.begin(); it != j.end(); ++it)
        todo.push_back({&it.value(), path ? item.at + "/" + it.key() : ""});
    } else if (j.is_array()) {
      for (std::size_t i = 0; i < j.size(); ++i) todo.push_back({&j[i], path ? item.at + "/" + std::to_string(i) : ""});
    } else if (out_of_integer_range(j)) {
      if (path) *path = item.at.empty() ? "/" : item.at;
      return &j;
    }
  }
  return nullptr;
}
}  // namespace json_checks_detail

template <class Json>
void require_integer_range(const Json& doc) {
  using namespace json_checks_detail;
  if (!find_out_of_range(doc, nullptr)) return;  // the common case: no path strings built
  std::string at;
  const Json* bad = find_out_of_range(doc, &at);
  throw Json::out_of_range::create(406, "number " + bad->dump() + " at " + at + " is out of range", nullptr);
}

/// The deepest nesting of arrays and objects in a JSON document gtbuild reads.
/// nlohmann's parser is iterative, but copying, comparing, dumping and
/// walking a document recurse once per level: 100,000 nested arrays in an
/// edit file overflowed the stack (issue 24). No file gtbuild reads nests
/// deeper than 4 levels.
constexpr int kMaxJsonDepth = 512;

/// A document nested deeper than kMaxJsonDepth. A nlohmann::json::exception,
/// so that every reader that names nlohmann's errors names this one too.
class JsonDepthError : public nlohmann::json::exception {
 public:
  explicit JsonDepthError(const std::string& what) : nlohmann::json::exception(0, what.c_str()) {}
};

/// Throws JsonDepthError ("nesting deeper than 512 levels at line L, column
/// C") when arrays and objects nest deeper than `limit` anywhere in `text`:
/// one pass over the bytes, before any document is built.
inline void check_json_depth(const std::string& text, int limit = kMaxJsonDepth) {
  int depth = 0;
  bool in_string = false;
  std::size_t line = 1, line_start = 0;
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (c == '\n') {
      ++line;
      line_start = i + 1;
    }
    if (in_string) {
      if (c == '\\')
        ++i;
      else if (c == '"')
        in_string = false;
      continue;
    }
    if (c == '"') {
      in_string = true;
    } else if (c == '[' || c == '{') {
      if (++depth > limit)
        throw JsonDepthError("nesting deeper than " + std::to_string(limit) + " levels at line " +
                             std::to_string(line) + ", column " + std::to_string(i - line_start + 1) +
                             " (arrays and objects within each other)");
    } else if (c == ']' || c == '}') {
      --depth;
    }
  }
}

/// check_json_depth, then Json::parse: what every reader of a JSON file uses.
template <class Json = nlohmann::json>
Json parse_json(const std::string& text) {
  check_json_depth(text);
  return Json::parse(text);
}

/// parse_json, then require_integer_range. Json is the caller's document
/// type: an ordered_json keeps the file's key order (coco.json is re-written).
template <class Json = nlohmann::json>
Json parse_checked_json(const std::string& text) {
  Json doc = parse_json<Json>(text);
  require_integer_range(doc);
  return doc;
}

}  // namespace gtbuild
