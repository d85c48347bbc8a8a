// gtbuild synth --out DIR --reference REFDIR [--seed S] [--sequences N | --images N]
//               [--objects MIN-MAX] [--raw-share F] [--noise kinect|gaussian] [--width W --height H]
#include <cstdio>
#include <string>

#include "cli_common.hpp"
#include "gtbuild/config/errors.hpp"
#include "gtbuild/synth/synth.hpp"

namespace gtbuild::cli {

namespace {
struct SynthArgs {
  std::string out, reference, objects = "1-10", noise = "kinect";
  synth::SynthConfig config;
};

/// "MIN-MAX" or "N".
void parse_objects(const std::string& text, synth::SynthConfig& c) {
  const auto dash = text.find('-');
  try {
    std::size_t used = 0;
    if (dash == std::string::npos) {
      c.objects_min = c.objects_max = std::stoi(text, &used);
      if (used != text.size()) throw std::invalid_argument("trailing characters");
    } else {
      const std::string lo = text.substr(0, dash), hi = text.substr(dash + 1);
      c.objects_min = std::stoi(lo, &used);
      if (used != lo.size()) throw std::invalid_argument("trailing characters");
      c.objects_max = std::stoi(hi, &used);
      if (used != hi.size()) throw std::invalid_argument("trailing characters");
    }
  } catch (const std::exception&) {
    throw ConfigError("synth: --objects must be MIN-MAX or N (e.g. 1-10), got '" + text + "'");
  }
}
}  // namespace

Command add_synth_command(CLI::App& app, GlobalArgs& global) {
  auto args = std::make_shared<SynthArgs>();
  CLI::App* cmd = app.add_subcommand(
      "synth", "generate synthetic RGB-D acquisition sequences with exact reference labels (docs/synthetic.md)");
  cmd->add_option("--out", args->out, "dataset directory to write (SPEC §1 layout)")->required();
  cmd->add_option("--reference", args->reference, "directory for the reference labels, noise-free depth, objects.json")
      ->required();
  cmd->add_option("--seed", args->config.seed, "random seed (same seed and options: byte-identical files)")
      ->capture_default_str();
  auto* seqs = cmd->add_option("--sequences", args->config.sequences, "number of sequences (instead of --images)");
  cmd->add_option("--images", args->config.images, "images that contain objects, summed over the sequences")
      ->capture_default_str()
      ->excludes(seqs);
  cmd->add_option("--objects", args->objects, "objects per sequence, MIN-MAX")->capture_default_str();
  cmd->add_option("--raw-share", args->config.raw_share,
                  "share of sequences written as raw/ bursts instead of filtered/")
      ->capture_default_str();
  cmd->add_option("--noise", args->noise,
                  "depth noise profile: kinect (calibrated on real Kinect v1 frames, docs/noise.md) or gaussian "
                  "(Nguyen et al. 2012, the profile before issue 18)")
      ->capture_default_str();
  cmd->add_option("--width", args->config.width, "image width [px]")->capture_default_str();
  cmd->add_option("--height", args->config.height, "image height [px]")->capture_default_str();
  return {cmd, [args, seqs, &global]() -> int {
            // 0 means "from --images" inside SynthConfig: given on the command line it is an error.
            if (seqs->count() > 0 && args->config.sequences < 1)
              throw ConfigError("synth: --sequences must be >= 1, got " + std::to_string(args->config.sequences));
            parse_objects(args->objects, args->config);
            args->config.sensor = synth::sensor_model(synth::parse_noise_profile(args->noise));
            const synth::CorpusSummary s = synth::write_corpus(args->config, args->out, args->reference);
            if (!global.quiet)
              std::fprintf(stderr,
                           "gtbuild: synth wrote %d sequences, %d images with objects, %d objects (%d under 1000 px), "
                           "%d bumps, %.1f s; dataset in %s, reference in %s\n",
                           s.sequences, s.images_with_objects, s.objects, s.objects_under_1000px, s.bumps, s.seconds,
                           args->out.c_str(), args->reference.c_str());
            return kExitOk;
          }};
}

}  // namespace gtbuild::cli
