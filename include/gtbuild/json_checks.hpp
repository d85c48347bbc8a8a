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
inline bool out_of_integer_range(const nlohmann::json& j) {
  constexpr double kLimit = 9.2e18;  // just below 2^63
  return (j.is_number_float() && !(std::abs(j.get<double>()) < kLimit)) ||
         (j.is_number_unsigned() &&
          j.get<std::uint64_t>() > static_cast<std::uint64_t>(std::numeric_limits<std::int64_t>::max()));
}

/// The first number out of range (depth first, iterative: nesting depth is
/// the input's), and with `path` its JSON pointer; nullptr if none.
inline const nlohmann::json* find_out_of_range(const nlohmann::json& doc, std::string* path) {
  struct Item {
    const nlohmann::json* j;
    std::string at;  // filled only when a path is wanted (the error case)
  };
  std::vector<Item> todo{{&doc, ""}};
  while (!todo.empty()) {
    Item item = std::move(todo.back());
    todo.pop_back();
    const nlohmann::json& j = *item.j;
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

inline void require_integer_range(const nlohmann::json& doc) {
  using namespace json_checks_detail;
  if (!find_out_of_range(doc, nullptr)) return;  // the common case: no path strings built
  std::string at;
  const nlohmann::json* bad = find_out_of_range(doc, &at);
  throw nlohmann::json::out_of_range::create(406, "number " + bad->dump() + " at " + at + " is out of range", nullptr);
}

/// nlohmann::json::parse, then require_integer_range.
inline nlohmann::json parse_checked_json(const std::string& text) {
  nlohmann::json doc = nlohmann::json::parse(text);
  require_integer_range(doc);
  return doc;
}

}  // namespace gtbuild
