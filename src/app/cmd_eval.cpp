// gtbuild eval --reference REFDIR (--labels OUTDIR | --predictions PRED --objects-from N)
//              [--json FILE] [--max-dist D] [--worst N] [--boundary-map contour|davis] [--boundary-px R]
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>

#include "cli_common.hpp"
#include "gtbuild/config/errors.hpp"
#include "gtbuild/io/files.hpp"
#include "gtbuild/io/safe_paths.hpp"
#include "gtbuild/pipeline/evaluate.hpp"

namespace gtbuild::cli {

namespace {
struct EvalArgs {
  std::string reference, labels, predictions, json, boundary_map = "contour";
  std::string max_dist, worst = "10", boundary_px;  // checked here: CLI11's range checks print a 309-digit bound
  int objects_from = 0;
  CLI::Option* max_dist_option = nullptr;
  CLI::Option* objects_from_option = nullptr;
};

/// --max-dist: a finite number of metres > 0.
double parse_max_dist(const std::string& text) {
  char* end = nullptr;
  errno = 0;
  const double v = std::strtod(text.c_str(), &end);
  if (text.empty() || *end != '\0' || errno == ERANGE || !std::isfinite(v))
    throw ConfigError("--max-dist " + text + ": must be a finite number of metres > 0");
  if (!(v > 0.0)) throw ConfigError("--max-dist " + text + ": must be > 0 (metres)");
  return v;
}

/// --worst: an integer 0..1000000.
std::size_t parse_worst(const std::string& text) {
  char* end = nullptr;
  errno = 0;
  const long long v = std::strtoll(text.c_str(), &end, 10);
  if (text.empty() || *end != '\0' || errno == ERANGE || v < 0 || v > 1000000)
    throw ConfigError("--worst " + text + ": must be an integer from 0 to 1000000 (frames to list)");
  return static_cast<std::size_t>(v);
}

/// --boundary-px: an integer 0..10000.
int parse_boundary_px(const std::string& text) {
  char* end = nullptr;
  errno = 0;
  const long long v = std::strtoll(text.c_str(), &end, 10);
  if (text.empty() || *end != '\0' || errno == ERANGE || v < 0 || v > 10000)
    throw ConfigError("--boundary-px " + text + ": must be an integer from 0 to 10000 (pixels)");
  return static_cast<int>(v);
}
}  // namespace

Command add_eval_command(CLI::App& app, GlobalArgs& global) {
  auto args = std::make_shared<EvalArgs>();
  CLI::App* cmd = app.add_subcommand("eval", "measure a labels tree (the output of build) against reference labels");
  cmd->add_option("--reference", args->reference,
                  "reference tree: <sequence>/<stem>.png (optional depth/, amodal/, objects.json), OCID-layout "
                  "sequences (<sequence>/label/) or a gtbuild output (<sequence>/labels/)")
      ->required();
  CLI::Option* labels =
      cmd->add_option("--labels", args->labels, "output directory of gtbuild build (<sequence>/labels/<stem>.png)");
  CLI::Option* predictions =
      cmd->add_option("--predictions", args->predictions,
                      "instead of --labels: a model's instance maps, <sequence>/<stem>.png (needs --objects-from)");
  labels->excludes(predictions);
  predictions->excludes(labels);
  args->objects_from_option =
      cmd->add_option("--objects-from", args->objects_from,
                      "--predictions: values >= N are object instances (1: 0 = background as UCN writes them; 2: "
                      "0 and 1 background as gtbuild and UOIS-Net write them)")
          ->check(CLI::Range(1, 65535));
  cmd->add_option("--boundary-map", args->boundary_map,
                  "boundary pixels of the boundary F-measure: contour (UOIS-Net, default) or davis (UCN)")
      ->check(CLI::IsMember({"contour", "davis"}));
  cmd->add_option("--boundary-px", args->boundary_px,
                  "boundary tolerance [px] (default: ceil(0.003 x image diagonal), 3 px at 640x480)");
  cmd->add_option("--json", args->json,
                  "write every figure to this JSON file (a regular file, replaced atomically; - for stdout)");
  args->max_dist_option =
      cmd->add_option("--max-dist", args->max_dist,
                      "d_max [m] applied to the reference's true depth (default: GT.MaxDist of the build)");
  cmd->add_option("--worst", args->worst, "how many worst frames to list (default 10)");
  return {cmd, [args, &global]() -> int {
            EvalOptions o;
            o.reference = args->reference;
            if (args->labels.empty() && args->predictions.empty())
              throw ConfigError("eval: give --labels OUTDIR (a build) or --predictions PRED (a model's label PNGs)");
            o.predictions = !args->predictions.empty();
            o.labels = o.predictions ? args->predictions : args->labels;
            if (o.predictions) {
              if (args->objects_from_option->count() == 0)
                throw ConfigError(
                    "--predictions: give --objects-from N, the first instance id of the predictions (1 when 0 is "
                    "the only background value, 2 when 1 is background too)");
              o.segmentation.prediction_first_object = static_cast<std::uint16_t>(args->objects_from);
            } else if (args->objects_from_option->count() > 0) {
              throw ConfigError("--objects-from: only with --predictions (gtbuild labels: objects from 2)");
            }
            o.segmentation.boundary_map = args->boundary_map == "davis" ? BoundaryMap::kDavis : BoundaryMap::kContour;
            if (!args->boundary_px.empty()) o.segmentation.boundary_radius = parse_boundary_px(args->boundary_px);
            if (args->max_dist_option->count() > 0) o.max_dist = parse_max_dist(args->max_dist);
            const std::size_t worst = parse_worst(args->worst);
            // The JSON file is an output: never inside the reference or the predictions (inputs), checked
            // before any work.
            if (!args->json.empty() && args->json != "-") {
              const auto json_path = resolved(args->json);
              if (lies_within(json_path, resolved(o.reference)))
                throw ConfigError("--json " + args->json + ": inside the reference " + args->reference +
                                  " (an input: write the figures elsewhere)");
              if (o.predictions && lies_within(json_path, resolved(o.labels)))
                throw ConfigError("--json " + args->json + ": inside the predictions " + args->predictions +
                                  " (an input: write the figures elsewhere)");
            }
            if (!args->json.empty()) check_output_file("--json", args->json);
            const EvalResult r = run_eval(o);
            // With --json -, the figures go to stdout instead of the table.
            if (args->json != "-") std::fputs(eval_table(r, worst).c_str(), stdout);
            std::fflush(stdout);
            if (!args->json.empty()) write_output_file("--json", args->json, eval_json(r, worst));
            for (const auto& w : r.warnings) std::fprintf(stderr, "gtbuild: warning: %s\n", w.c_str());
            for (const auto& f : r.failures)
              std::fprintf(stderr, "gtbuild: error: %s: %s\n", f.id.c_str(), f.message.c_str());
            if (!global.quiet || !r.failures.empty())
              std::fprintf(stderr, "gtbuild: %zu of %zu sequences evaluated, %zu failed%s%s\n", r.evaluated(),
                           r.sequences.size(), r.failures.size(), args->json.empty() ? "" : "; JSON in ",
                           args->json.c_str());
            return r.exit_code();
          }};
}

}  // namespace gtbuild::cli
