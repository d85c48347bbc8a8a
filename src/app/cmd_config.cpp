// gtbuild config [--config FILE] [--set ...] [--list]
#include <cstdio>

#include "cli_common.hpp"
#include "gtbuild/config_io.hpp"

namespace gtbuild::cli {

Command add_config_command(CLI::App& app, GlobalArgs&) {
  struct Args {
    ConfigArgs config;
    bool list = false;
    bool markdown = false;
  };
  auto args = std::make_shared<Args>();
  CLI::App* cmd = app.add_subcommand("config", "print the effective configuration, or list the items");
  args->config.add_to(cmd);
  cmd->add_flag("--list", args->list, "list every item with type, unit, range and meaning");
  cmd->add_flag("--markdown", args->markdown, "the item list as a Markdown table (docs/configuration.md)");
  return {cmd, [args]() -> int {
            // --config and --set are checked whatever is printed: a bad value is exit 2 also with --list.
            const Config config = args->config.load();
            if (args->markdown) {
              const Config defaults;
              std::printf("| item | type | unit | range | default | meaning |\n|---|---|---|---|---|---|\n");
              auto cell = [](std::string s) {  // '|' would end the table cell
                for (std::size_t p = s.find('|'); p != std::string::npos; p = s.find('|', p + 2)) s.replace(p, 1, "\\|");
                return s;
              };
              for (const auto& it : config_items())
                std::printf("| `%s` | %s | %s | %s | `%s` | %s |\n", it.name.c_str(), it.type.c_str(),
                            it.unit.c_str(), cell(it.range).c_str(),
                            cell(get_config_item(defaults, it.name)).c_str(), cell(it.description).c_str());
              return kExitOk;
            }
            if (args->list) {
              std::printf("%-32s %-8s %-9s %-24s %s\n", "item", "type", "unit", "range", "meaning");
              for (const auto& it : config_items())
                std::printf("%-32s %-8s %-9s %-24s %s\n", it.name.c_str(), it.type.c_str(), it.unit.c_str(),
                            it.range.c_str(), it.description.c_str());
              return kExitOk;
            }
            std::printf("%s\n", config_to_json(config).c_str());
            return kExitOk;
          }};
}

}  // namespace gtbuild::cli
