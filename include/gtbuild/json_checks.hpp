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
inline void require_integer_range(const nlohmann::json& doc) {
  constexpr double kLimit = 9.2e18;  // just below 2^63
  std::vector<std::pair<const nlohmann::json*, std::string>> todo{{&doc, ""}};
  while (!todo.empty()) {  // iterative: nesting depth is the input's
    const auto [j, at] = todo.back();
    todo.pop_back();
    if (j->is_object()) {
      for (auto it = j->begin(); it != j->end(); ++it) todo.emplace_back(&it.value(), at + "/" + it.key());
    } else if (j->is_array()) {
      for (std::size_t i = 0; i < j->size(); ++i) todo.emplace_back(&(*j)[i], at + "/" + std::to_string(i));
    } else if ((j->is_number_float() && !(std::abs(j->get<double>()) < kLimit)) ||
               (j->is_number_unsigned() &&
                j->get<std::uint64_t>() > static_cast<std::uint64_t>(std::numeric_limits<std::int64_t>::max()))) {
      throw nlohmann::json::out_of_range::create(
          406, "number " + j->dump() + " at " + (at.empty() ? std::string("/") : at) + " is out of range", nullptr);
    }
  }
}

/// nlohmann::json::parse, then require_integer_range.
inline nlohmann::json parse_checked_json(const std::string& text) {
  nlohmann::json doc = nlohmann::json::parse(text);
  require_integer_range(doc);
  return doc;
}

}  // namespace gtbuild
