// gtbuild config [--config FILE] [--set ...] [--list | --markdown | --explain DATASET]
#include <cstdio>

#include "cli_common.hpp"
#include "gtbuild/config/config_io.hpp"
#include "gtbuild/io/dataset.hpp"

namespace gtbuild::cli {

namespace {

const char* form_name(SequenceForm f) {
  return f == SequenceForm::kPng ? "png" : f == SequenceForm::kPcd ? "pcd" : "bag";
}

/// Where a sequence's depth camera comes from, in words.
std::string camera_text(const SequenceSource& s) {
  if (s.form == SequenceForm::kPcd && s.camera_origin == CameraOrigin::kDefault)
    return "fitted to the points of each cloud (no camera.json)";
  std::string t = s.camera_source.empty() ? s.camera_file : s.camera_source;
  if (!s.camera.distortion.none()) t += ", with lens distortion";
  return t;
}

/// How the colour reaches the depth image's pixels.
std::string colour_text(const SequenceSource& s) {
  const bool has_colour = s.form == SequenceForm::kBag   ? (s.bag && !s.bag->colour_topic.empty())
                          : s.form == SequenceForm::kPcd ? true
                                                         : (!s.frames.empty() && s.frames.front().rgb);
  if (!has_colour) return "none";
  if (s.form == SequenceForm::kPcd) return "the clouds' (if they have rgb)";
  std::string where = s.form == SequenceForm::kBag ? "topic " + s.bag->colour_topic : std::string("rgb/");
  if (s.colour_camera)
    return where + ", registered to the depth through the colour camera and the depth-to-colour extrinsics of " +
           (s.camera_origin == CameraOrigin::kRecording && s.camera_file.empty() ? "the recording" : s.camera_file);
  return where + ", taken as registered already (it must have the depth's size)";
}

/// `gtbuild config --explain DATASET`: the configuration's sources, then each
/// sequence's form, frames, camera and colour, as a build would find them.
int explain(const ConfigArgs& args, const Config& config, const std::string& dataset) {
  std::printf("configuration: the built-in defaults");
  if (!args.file.empty()) std::printf(", then %s", args.file.c_str());
  for (const std::string& s : args.sets) std::printf(", then --set %s", s.c_str());
  std::printf("\n");
  DiscoveryOptions options;
  options.bag = config.bag;
  const Discovery d = discover_dataset(dataset, options);
  std::printf("dataset %s: %zu sequences, %zu that cannot be read\n", dataset.c_str(), d.sequences.size(),
              d.failures.size());
  std::size_t defaults = 0;
  for (const SequenceSource& s : d.sequences) {
    std::printf("\n%s (%s, %zu frames)\n", s.id.c_str(), form_name(s.form), s.frames.size());
    std::printf("  camera: %s\n", camera_text(s).c_str());
    std::printf("    fx %g  fy %g  cx %g  cy %g px, depth_scale %g m", s.camera.fx, s.camera.fy, s.camera.cx,
                s.camera.cy, s.camera.depth_scale);
    if (s.camera.width > 0) std::printf(", for %dx%d images", s.camera.width, s.camera.height);
    std::printf("\n");
    if (s.form == SequenceForm::kBag && s.bag)
      std::printf("  depth: topic %s (%s)\n", s.bag->depth_topic.c_str(), s.bag->depth_encoding.c_str());
    std::printf("  colour: %s\n", colour_text(s).c_str());
    if (s.camera_origin == CameraOrigin::kDefault && s.form != SequenceForm::kPcd) {
      std::printf("  warning: %s\n", default_camera_warning(s).c_str());
      ++defaults;
    }
  }
  for (const SequenceFailure& f : d.failures)
    std::printf("\n%s: cannot be read: %s\n", f.id.c_str(), f.message.c_str());
  for (const std::string& w : d.warnings) std::printf("\nwarning: %s\n", w.c_str());
  if (defaults > 0) std::printf("\n%zu sequences use the default camera\n", defaults);
  return kExitOk;
}

}  // namespace

Command add_config_command(CLI::App& app, GlobalArgs&) {
  struct Args {
    ConfigArgs config;
    bool list = false;
    bool markdown = false;
    std::string explain;
  };
  auto args = std::make_shared<Args>();
  CLI::App* cmd = app.add_subcommand("config", "print the effective configuration, or list the items");
  args->config.add_to(cmd);
  cmd->add_flag("--list", args->list, "list every item with type, unit, range and meaning");
  cmd->add_flag("--markdown", args->markdown, "the item list as a Markdown table (docs/configuration.md)");
  cmd->add_option("--explain", args->explain,
                  "DATASET: where the configuration came from, and for each sequence of DATASET its form, frames, "
                  "camera (camera.json, the recording, or the default) and colour");
  return {cmd, [args]() -> int {
            // --config and --set are checked whatever is printed: a bad value is exit 2 also with --list.
            const Config config = args->config.load();
            if (!args->explain.empty()) return explain(args->config, config, args->explain);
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
