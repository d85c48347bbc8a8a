// The sections of report/index.html of a build (report_sections.cpp): each a
// function of the build's results and options, put on the page by report.cpp.
#pragma once

#include <cstdint>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "gtbuild/pipeline/build.hpp"
#include "report_svg.hpp"
#include "review.hpp"

namespace gtbuild {
namespace build_report {

/// Where the report's links point to: the sequences' outputs below OUT.
struct Links {
  std::filesystem::path out;  ///< OUT on disk (to check that a thumbnail exists)
  std::string to_out;         ///< relative URL from the report's directory to OUT
  bool overlays = true;
  std::string thumb(const std::string& id, const std::string& stem) const {
    return to_out + id + "/thumbs/" + stem + ".jpg";
  }
  std::string overlay(const std::string& id, const std::string& stem) const {
    return to_out + id + "/overlay/" + stem + ".png";
  }
  bool has_thumb(const std::string& id, const std::string& stem) const {
    std::error_code ec;
    return std::filesystem::is_regular_file(out / id / "thumbs" / (stem + ".jpg"), ec);
  }
  /// An <img> of the thumbnail, linked to the full overlay when there is one.
  std::string picture(const std::string& id, const std::string& stem, int width = 0) const {
    std::string img = "<img src=\"" + report::html(report::url_path(thumb(id, stem))) + "\"" +
                      (width ? " width=\"" + std::to_string(width) + "\"" : "") + " alt=\"" +
                      report::html(id + " " + stem) + "\">";
    if (!overlays) return img;
    return "<a href=\"" + report::html(report::url_path(overlay(id, stem))) + "\">" + img + "</a>";
  }
};

/// The corpus' figures over its complete sequences.
struct Corpus {
  std::int64_t built = 0, frames = 0, images = 0, objects_placed = 0, objects_found = 0;
  std::int64_t pixels = 0, labelled = 0, object_pixels = 0, disturbed = 0, cc_removed = 0;
  std::int64_t edits_applied = 0, edits_stale = 0;
  std::map<std::int64_t, std::int64_t> per_image;  ///< objects visible -> images
  std::vector<std::int64_t> sizes;                 ///< pixels of each object found, when placed
};

Corpus corpus_of(const BuildResult& r);
std::string summary_section(const BuildResult& r, const Corpus& c);
std::string plots_section(const BuildResult& r, const Corpus& c);
std::string problems_section(const BuildResult& r);
std::string quality_section(const BuildResult& r, const BuildOptions& o, const Links& links);
std::string gallery_section(const BuildResult& r, const Links& links);
std::string review_section(const ReviewQueue& q, const Links& links);
std::string parameters_section(const BuildOptions& o);
std::string provenance_section(const BuildOptions& o, const Links& links);

}  // namespace build_report
}  // namespace gtbuild
