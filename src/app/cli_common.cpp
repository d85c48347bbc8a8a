#include "cli_common.hpp"

#include "gtbuild/config/config_io.hpp"

namespace gtbuild::cli {

void ConfigArgs::add_to(CLI::App* app) {
  app->add_option("--config", file, "configuration file (JSON, items as in configs/default.json)");
  app->add_option("--set", sets, "override one item, e.g. --set GT.MaxDist=1.4 (repeatable)")
      ->allow_extra_args(false);
}

Config ConfigArgs::load() const {
  Config c;
  if (!file.empty()) apply_config_file(c, file);
  for (const auto& s : sets) apply_config_assignment(c, s);
  validate_config(c);
  return c;
}

}  // namespace gtbuild::cli
