// Configuration items: defaults, files, --set, validation with the item's name.
#include <gtest/gtest.h>

#include "gtbuild/config/config_io.hpp"
#include "test_support.hpp"

namespace gtbuild {
namespace {

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

TEST(Config, DefaultsKeepTheReportsThresholdsAndAddTheMeasuredExtensions) {
  // docs/quality.md: τ_GT, α_GT and d_max stay the report's; the rest was chosen by measurement.
  const Config c;
  EXPECT_DOUBLE_EQ(c.label.difference_threshold, 0.010);
  EXPECT_DOUBLE_EQ(c.label.perc_threshold, 0.80);
  EXPECT_DOUBLE_EQ(c.label.max_dist, 2.0);
  EXPECT_EQ(c.label.min_component_size, 30);
  EXPECT_DOUBLE_EQ(c.label.min_component_area, 3.0);
  EXPECT_TRUE(c.label.newly_defined_changed);
  EXPECT_TRUE(c.label.bump.recover);
  EXPECT_EQ(c.cluster.method, ClusterMethod::multimodal);
}

TEST(Config, ShippedConfigsParseAndValidate) {
  for (const char* name : {"default.json", "arp3d-tr4.json"}) {
    Config c;
    const std::string path = std::string(GTBUILD_SOURCE_DIR) + "/configs/" + name;
    ASSERT_NO_THROW(apply_config_file(c, path)) << path;
    EXPECT_NO_THROW(validate_config(c));
  }
}

TEST(Config, DefaultJsonIsTheBuiltInDefault) {
  // configs/default.json is what a build without --config uses: they must not drift.
  Config from_file;
  from_file.label.max_dist = 99.0;  // anything the file must overwrite
  apply_config_file(from_file, std::string(GTBUILD_SOURCE_DIR) + "/configs/default.json");
  EXPECT_EQ(config_to_json(from_file), config_to_json(Config{}));
}

TEST(Config, Arp3dConfigHasTable1Values) {
  Config c;
  apply_config_file(c, std::string(GTBUILD_SOURCE_DIR) + "/configs/arp3d-tr4.json");
  EXPECT_DOUBLE_EQ(c.label.difference_threshold, 0.010);
  EXPECT_DOUBLE_EQ(c.label.perc_threshold, 0.80);
  EXPECT_DOUBLE_EQ(c.label.max_dist, 2.0);
  EXPECT_EQ(c.label.min_component_size, 1000);
  EXPECT_FALSE(c.label.newly_defined_changed);
  EXPECT_DOUBLE_EQ(c.label.depth_quadratic, 0.0);
  // The report's rules: none of gtbuild's extensions, its clustering method.
  EXPECT_FALSE(c.label.fill_dropouts);
  EXPECT_FALSE(c.label.bump.recover);
  EXPECT_FALSE(c.label.refine.trim);
  EXPECT_FALSE(c.label.refine.extend);
  EXPECT_DOUBLE_EQ(c.label.grow_threshold, 0.0);
  EXPECT_DOUBLE_EQ(c.label.min_significance, 0.0);
  EXPECT_DOUBLE_EQ(c.label.min_component_area, 0.0);
  EXPECT_EQ(c.cluster.method, ClusterMethod::planar);
}

TEST(Config, JsonRoundTripIsComplete) {
  Config c;
  set_config_item(c, "GT.MaxDist", "1.4");
  set_config_item(c, "Cluster.Method", "vccs");
  set_config_item(c, "GT.NewlyDefinedAsChanged", "true");
  Config d;
  apply_config_json(d, config_to_json(c), "roundtrip");
  EXPECT_EQ(config_to_json(c), config_to_json(d));
  EXPECT_EQ(d.cluster.method, ClusterMethod::vccs);
  EXPECT_DOUBLE_EQ(d.label.max_dist, 1.4);
  // Every item appears in the written configuration.
  for (const auto& it : config_items()) EXPECT_NE(config_to_json(c).find('"' + it.name + '"'), std::string::npos);
}

TEST(Config, NestedObjectsAreAccepted) {
  Config c;
  apply_config_json(c, R"({"GT": {"MaxDist": 3.0, "PercThreshold": 0.5}, "_comment": "x"})", "nested");
  EXPECT_DOUBLE_EQ(c.label.max_dist, 3.0);
  EXPECT_DOUBLE_EQ(c.label.perc_threshold, 0.5);
}

TEST(Config, ErrorsNameTheItem) {
  Config c;
  EXPECT_NE(error_of([&] { set_config_item(c, "GT.PercThreshold", "1.5"); }).find("'GT.PercThreshold'"),
            std::string::npos);
  EXPECT_NE(error_of([&] { set_config_item(c, "GT.DifferenceThreshold", "-0.01"); }).find("out of range"),
            std::string::npos);
  EXPECT_NE(error_of([&] { set_config_item(c, "GT.MaxDist", "0"); }).find("GT.MaxDist"), std::string::npos);
  EXPECT_NE(error_of([&] { set_config_item(c, "GT.minConnectedComponentSize", "10.5"); }).find("integer"),
            std::string::npos);
  EXPECT_NE(error_of([&] { set_config_item(c, "GT.Connectivity", "6"); }).find("4 | 8"), std::string::npos);
  EXPECT_NE(error_of([&] { set_config_item(c, "Cluster.Method", "kmeans"); }).find("'kmeans'"), std::string::npos);
  EXPECT_NE(error_of([&] { set_config_item(c, "GT.maxdist", "1"); }).find("did you mean 'GT.MaxDist'"),
            std::string::npos);
  EXPECT_NE(error_of([&] { apply_config_assignment(c, "GT.MaxDist"); }).find("ITEM=VALUE"), std::string::npos);
  EXPECT_NE(error_of([&] { set_config_item(c, "GT.NewlyDefinedAsChanged", "yes"); }).find("boolean"),
            std::string::npos);
  // Failed sets leave the configuration as it was.
  EXPECT_DOUBLE_EQ(c.label.perc_threshold, 0.8);
}

TEST(Config, FileErrorsNameFileAndPosition) {
  Config c;
  const std::string e = error_of([&] { apply_config_json(c, "{\n  \"GT.MaxDist\": 2.0,\n  oops\n}", "cfg.json"); });
  EXPECT_NE(e.find("cfg.json"), std::string::npos);
  EXPECT_NE(e.find("line 3"), std::string::npos) << e;
  const std::string u = error_of([&] { apply_config_json(c, R"({"GT.Unknown": 1})", "cfg.json"); });
  EXPECT_NE(u.find("cfg.json: config item 'GT.Unknown': unknown item"), std::string::npos) << u;
  EXPECT_NE(error_of([&] { apply_config_file(c, "/nonexistent/cfg.json"); }).find("/nonexistent/cfg.json"),
            std::string::npos);
  // All or nothing: a bad file changes nothing.
  const std::string before = config_to_json(c);
  EXPECT_THROW(apply_config_json(c, R"({"GT.MaxDist": 1.0, "GT.PercThreshold": 7})", "x"), ConfigError);
  EXPECT_EQ(config_to_json(c), before);
}

TEST(Config, CrossItemValidation) {
  Config c;
  c.cluster.vccs.voxel_resolution = 0.1;
  c.cluster.vccs.seed_resolution = 0.05;
  EXPECT_NE(error_of([&] { validate_config(c); }).find("VCCS.SeedResolution"), std::string::npos);
  Config d;
  d.label.perc_threshold = 2.0;  // set by code, not by JSON: still caught
  EXPECT_NE(error_of([&] { validate_config(d); }).find("GT.PercThreshold"), std::string::npos);
}

// Each closed choice (an enum of config.hpp): every written name parses to its
// value and is written back as the same name; another name, or a non-string,
// is refused with the item's name and its choices.
template <class E>
void expect_choice_round_trip(const std::string& item, const std::vector<std::string>& names) {
  EXPECT_EQ(choice_names<E>(), names) << item;
  for (std::size_t i = 0; i < names.size(); ++i) {
    Config c;
    set_config_item(c, item, names[i]);
    EXPECT_EQ(get_config_item(c, item), "\"" + names[i] + "\"") << item;
    EXPECT_EQ(choice_name(static_cast<E>(i)), names[i]) << item;
    E e{};
    ASSERT_TRUE(choice_from_name(names[i], e)) << names[i];
    EXPECT_EQ(static_cast<std::size_t>(e), i) << item;
    Config d;
    apply_config_json(d, "{\"" + item + "\": \"" + names[i] + "\"}", "test");
    EXPECT_EQ(config_to_json(c), config_to_json(d)) << item;
  }
  std::string range;
  for (const auto& n : names) range += (range.empty() ? "" : " | ") + n;
  Config c;
  EXPECT_EQ(error_of([&] { set_config_item(c, item, "nonsense"); }),
            "config item '" + item + "': 'nonsense' is not one of " + range);
  EXPECT_NE(error_of([&] {
              apply_config_json(c, "{\"" + item + "\": 3}", "test");
            }).find(item + "': expected one of " + range + ", got 3"),
            std::string::npos);
  E e{};
  EXPECT_FALSE(choice_from_name("nonsense", e));
  EXPECT_EQ(choice_name(static_cast<E>(names.size())), "") << "a value outside the enum has no name";
}

TEST(Config, ClosedChoicesParseAndPrintTheirNames) {
  expect_choice_round_trip<BagGrouping>("Bag.Grouping", {"pause", "marker"});
  expect_choice_round_trip<ClusterMethod>("Cluster.Method", {"pixel", "vccs", "planar", "multimodal"});
  expect_choice_round_trip<MultimodalCombine>("Multimodal.Combine", {"max", "sum"});
  expect_choice_round_trip<MultimodalCompare>("Multimodal.Compare", {"mean", "border"});
  expect_choice_round_trip<MotionAction>("Motion.Action", {"fail", "warn", "ignore"});
}

TEST(Config, ClosedChoiceDefaultsAreWrittenAsBefore) {
  // The defaults as configs/default.json and every written configuration name them.
  const Config c;
  EXPECT_EQ(get_config_item(c, "Bag.Grouping"), "\"pause\"");
  EXPECT_EQ(get_config_item(c, "Cluster.Method"), "\"multimodal\"");
  EXPECT_EQ(get_config_item(c, "Multimodal.Combine"), "\"max\"");
  EXPECT_EQ(get_config_item(c, "Multimodal.Compare"), "\"mean\"");
  EXPECT_EQ(get_config_item(c, "Motion.Action"), "\"fail\"");
}

}  // namespace
}  // namespace gtbuild
