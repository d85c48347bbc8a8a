// Configuration items: names, units, ranges; JSON and --set parsing.
// The one place that maps item names (GT.DifferenceThreshold, ...) to the
// fields of the config structs.
#pragma once

#include <string>
#include <vector>

#include "gtbuild/config/errors.hpp"
#include "gtbuild/core/config.hpp"

namespace gtbuild {

struct ConfigItemInfo {
  std::string name;         ///< e.g. "GT.DifferenceThreshold"
  std::string type;         ///< number | integer | boolean | string
  std::string unit;         ///< "m", "fraction", "px", ... or ""
  std::string range;        ///< human-readable range or choices
  std::string description;
};

/// The value of E written as `name` (choice_names<E>()); false for another name.
template <class E>
bool choice_from_name(const std::string& name, E& value) {
  const auto names = choice_names<E>();
  for (std::size_t i = 0; i < names.size(); ++i)
    if (names[i] == name) {
      value = static_cast<E>(i);
      return true;
    }
  return false;
}

/// Every item, in documentation order.
std::vector<ConfigItemInfo> config_items();

/// Apply a JSON configuration document (flat {"GT.MaxDist": 2.0} or nested
/// {"GT": {"MaxDist": 2.0}}) on top of `config`. `source` names the file in errors.
void apply_config_json(Config& config, const std::string& text, const std::string& source);

/// Read and apply a configuration file. Throws ConfigError naming the file.
void apply_config_file(Config& config, const std::string& path);

/// --set ITEM=VALUE. Throws ConfigError naming the item.
void apply_config_assignment(Config& config, const std::string& assignment);
void set_config_item(Config& config, const std::string& item, const std::string& value);

/// Current value of one item, as JSON text (e.g. "0.01", "\"vccs\"", "true").
std::string get_config_item(const Config& config, const std::string& item);

/// Cross-item checks (after all items were applied). Throws ConfigError.
void validate_config(const Config& config);

/// The effective configuration as a JSON document (flat item names, fixed order).
std::string config_to_json(const Config& config, int indent = 2);

/// Byte offset -> "line L, column C" (1-based) for parse error messages.
std::string text_location(const std::string& text, std::size_t byte_offset);

}  // namespace gtbuild
