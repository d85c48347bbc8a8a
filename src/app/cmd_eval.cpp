// gtbuild eval --reference REFDIR --labels OUTDIR [--json FILE] [--max-dist D] [--worst N]
#include <cstdio>

#include "cli_common.hpp"
#include "gtbuild/errors.hpp"
#include "gtbuild/evaluate.hpp"
#include "gtbuild/files.hpp"

namespace gtbuild::cli {

namespace {
struct EvalArgs {
  std::string reference, labels, json;
  double max_dist = 0.0;
  std::size_t worst = 10;
  CLI::Option* max_dist_option = nullptr;
};
}  // namespace

Command add_eval_command(CLI::App& app, GlobalArgs& global) {
  auto args = std::make_shared<EvalArgs>();
  CLI::App* cmd = app.add_subcommand("eval", "measure a labels tree (the output of build) against reference labels");
  cmd->add_option("--reference", args->reference,
                  "reference tree: <sequence>/<stem>.png, optional depth/, objects.json")
      ->required();
  cmd->add_option("--labels", args->labels, "output directory of gtbuild build (<sequence>/labels/<stem>.png)")
      ->required();
  cmd->add_option("--json", args->json, "write every figure to this JSON file (atomically)");
  args->max_dist_option =
      cmd->add_option("--max-dist", args->max_dist,
                      "d_max [m] applied to the reference's true depth (default: GT.MaxDist of the build)")
          ->check(CLI::PositiveNumber);
  cmd->add_option("--worst", args->worst, "how many worst frames to list (default 10)")->check(CLI::NonNegativeNumber);
  return {cmd, [args, &global]() -> int {
            EvalOptions o;
            o.reference = args->reference;
            o.labels = args->labels;
            if (args->max_dist_option->count() > 0) o.max_dist = args->max_dist;
            const EvalResult r = run_eval(o);
            std::fputs(eval_table(r, args->worst).c_str(), stdout);
            std::fflush(stdout);
            if (!args->json.empty()) {
              try {
                write_file_atomic(args->json, eval_json(r, args->worst));
              } catch (const std::runtime_error& e) {
                throw ConfigError(std::string("--json: ") + e.what());
              }
            }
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
