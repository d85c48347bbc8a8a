// Edit files: parsing, every validation error (file, edit index and field in
// the message), checks against a sequence's frames and image size.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "coco_rle_reference.hpp"
#include "gtbuild/config/errors.hpp"
#include "gtbuild/io/dataset.hpp"
#include "gtbuild/io/edits_io.hpp"
#include "gtbuild/io/rle.hpp"
#include "test_support.hpp"

namespace gtbuild {
namespace {

using ::testing::HasSubstr;

const char* kFile = "data/seq/edits.json";

EditFile parse(const std::string& text, std::vector<EditProblem>& problems) {
  return parse_edit_file(text, kFile, problems);
}

/// The one problem of a document with a single edit `edit_json`.
EditProblem only_problem(const std::string& edit_json) {
  std::vector<EditProblem> problems;
  const EditFile f = parse("{\"edits\": [" + edit_json + "]}", problems);
  EXPECT_TRUE(f.edits.empty()) << "an edit with a problem must be left out";
  EXPECT_EQ(problems.size(), 1u) << edit_json << "\n" << problems_text(problems);
  return problems.empty() ? EditProblem{} : problems.front();
}

TEST(EditFileParse, EveryOpWithItsFields) {
  std::vector<EditProblem> problems;
  const EditFile f = parse(R"({"comment": "fixes of seq 3",
    "edits": [
      {"frame": "0003", "op": "reassign", "cluster_at": [412, 230], "label_at": [300, 251]},
      {"frame": "0003", "op": "reassign", "cluster_at": [120, 40], "label": 1, "comment": "shadow"},
      {"frame": "0005", "op": "filter_components", "min_size": 400},
      {"frame": "0006", "op": "fill_polygon", "points": [[10,10],[60,10],[60,80]], "label": 6},
      {"frame": "0006", "op": "erase", "cluster_at": [5, 6]},
      {"frame": "0007", "op": "erase", "points": [[1,2],[3,4],[5,0]], "to": "background"},
      {"frame": "0007", "op": "merge", "from": 7, "into": 4},
      {"op": "set_class", "label": 4, "class": "mug"}
    ]})",
                           problems);
  ASSERT_TRUE(problems.empty()) << problems_text(problems);
  ASSERT_EQ(f.edits.size(), 8u);
  for (std::size_t i = 0; i < f.edits.size(); ++i) EXPECT_EQ(f.edits[i].index, i);
  const auto& r0 = std::get<Reassign>(f.edits[0].op);
  EXPECT_EQ(f.edits[0].frame, "0003");
  EXPECT_EQ(r0.cluster_at, (PixelPos{412, 230}));
  ASSERT_TRUE(r0.label_at);
  EXPECT_EQ(*r0.label_at, (PixelPos{300, 251}));
  EXPECT_FALSE(r0.label);
  EXPECT_EQ(std::get<Reassign>(f.edits[1].op).label, std::uint16_t{1});
  EXPECT_EQ(std::get<FilterComponents>(f.edits[2].op).min_size, 400);
  const auto& p = std::get<FillPolygon>(f.edits[3].op);
  EXPECT_EQ(p.label, 6);
  EXPECT_EQ(p.points, (std::vector<PixelPos>{{10, 10}, {60, 10}, {60, 80}}));
  const auto& e4 = std::get<Erase>(f.edits[4].op);
  EXPECT_EQ(e4.to, EraseTo::kNone) << "erase goes to 0 unless told otherwise";
  EXPECT_EQ(*e4.cluster_at, (PixelPos{5, 6}));
  const auto& e5 = std::get<Erase>(f.edits[5].op);
  EXPECT_EQ(e5.to, EraseTo::kBackground);
  EXPECT_EQ(e5.points.size(), 3u);
  EXPECT_EQ(std::get<Merge>(f.edits[6].op).from, 7);
  EXPECT_EQ(std::get<Merge>(f.edits[6].op).into, 4);
  EXPECT_EQ(std::get<SetClass>(f.edits[7].op).class_name, "mug");
  EXPECT_TRUE(f.edits[7].frame.empty());
}

TEST(EditFileParse, SyntaxErrorNamesFileLineAndColumn) {
  std::vector<EditProblem> problems;
  parse("{\n  \"edits\": [\n    {\"frame\": \"0001\" \"op\": \"merge\"}\n  ]\n}\n", problems);
  ASSERT_EQ(problems.size(), 1u);
  // The position is the last character of the offending token ("op", columns 22..25).
  EXPECT_EQ(problems[0].message(),
            "data/seq/edits.json: invalid JSON at line 3, column 25: syntax error while parsing object - unexpected "
            "string literal; expected '}'");
}

TEST(EditFileParse, UnknownOp) {
  const EditProblem p = only_problem(R"({"frame": "0001", "op": "recolor", "label": 2})");
  EXPECT_EQ(p.index, std::size_t{0});
  EXPECT_EQ(p.field, "op");
  EXPECT_THAT(p.message(), HasSubstr("data/seq/edits.json: edits[0].op: unknown op 'recolor'"));
}

TEST(EditFileParse, UnknownField) {
  const EditProblem p = only_problem(R"({"frame": "0001", "op": "merge", "from": 3, "into": 2, "colour": 1})");
  EXPECT_THAT(p.message(), HasSubstr("data/seq/edits.json: edits[0].colour: unknown field for op merge"));
}

TEST(EditFileParse, PolygonWithFewerThanThreePoints) {
  const EditProblem p = only_problem(R"({"frame": "0001", "op": "fill_polygon", "points": [[1,1],[5,5]], "label": 2})");
  EXPECT_THAT(p.message(), HasSubstr("edits[0].points: a polygon needs at least 3 points, got 2"));
}

TEST(EditFileParse, FieldRules) {
  struct Case {
    std::string edit, field, says;
  };
  const std::vector<Case> cases = {
      {R"({"op": "merge", "from": 3, "into": 2})", "frame", "missing"},
      {R"({"frame": "0001", "from": 3, "into": 2})", "op", "missing"},
      {R"({"frame": "0001", "op": "fill_polygon", "points": [[1,1],[5,5],[1,5]]})", "label", "missing"},
      {R"({"frame": "0001", "op": "reassign", "cluster_at": [1, 2]})", "label", "give label"},
      {R"({"frame": "0001", "op": "reassign", "cluster_at": [1, 2], "label": 1, "label_at": [3, 3]})", "label_at",
       "not both"},
      {R"({"frame": "0001", "op": "reassign", "cluster_at": [1.5, 2], "label": 1})", "cluster_at", "two integers"},
      {R"({"frame": "0001", "op": "reassign", "cluster_at": [1, 2, 3], "label": 1})", "cluster_at", "two integers"},
      {R"({"frame": "0001", "op": "reassign", "cluster_at": [-1, 2], "label": 1})", "cluster_at", "outside the image"},
      {R"({"frame": "0001", "op": "reassign", "cluster_at": [1, 2], "label": 70000})", "label", "out of range"},
      {R"({"frame": "0001", "op": "reassign", "cluster_at": [1, 2], "label": "2"})", "label", "must be an integer"},
      {R"({"frame": "0001", "op": "fill_polygon", "points": [[1,1],[5,5],[1,"x"]], "label": 2})", "points[2]",
       "two integers"},
      {R"({"frame": "0001", "op": "filter_components", "min_size": 0})", "min_size", "out of range"},
      {R"({"frame": "0001", "op": "erase"})", "cluster_at", "missing"},
      {R"({"frame": "0001", "op": "erase", "cluster_at": [1, 1], "points": [[1,1],[5,5],[1,5]]})", "points",
       "not both"},
      {R"({"frame": "0001", "op": "erase", "cluster_at": [1, 1], "to": "floor"})", "to", "\"background\""},
      {R"({"frame": "0001", "op": "merge", "from": 3, "into": 3})", "into", "into itself"},
      {R"({"frame": "0001", "op": "merge", "from": 1, "into": 3})", "from", "out of range [2,"},
      {R"({"op": "set_class", "label": 3, "class": ""})", "class", "non-empty string"},
      {R"({"frame": "0001", "op": "set_class", "label": 3, "class": "mug"})", "frame", "takes no frame"},
      {R"({"frame": 3, "op": "merge", "from": 3, "into": 2})", "frame", "non-empty string"},
      {R"([1, 2])", "", "must be a JSON object"},
  };
  for (const Case& c : cases) {
    const EditProblem p = only_problem(c.edit);
    EXPECT_EQ(p.file, kFile);
    EXPECT_EQ(p.index, std::size_t{0}) << c.edit;
    EXPECT_EQ(p.field, c.field) << c.edit << " -> " << p.message();
    EXPECT_THAT(p.reason, HasSubstr(c.says)) << c.edit;
    EXPECT_THAT(p.message(), HasSubstr(std::string(kFile) + ": edits[0]" + (c.field.empty() ? "" : "." + c.field)));
  }
}

TEST(EditFileParse, DocumentShape) {
  auto problems_of = [](const std::string& text) {
    std::vector<EditProblem> p;
    parse(text, p);
    return p;
  };
  EXPECT_THAT(problems_of("[]").at(0).message(), HasSubstr("must be a JSON object"));
  EXPECT_THAT(problems_of("{}").at(0).message(), HasSubstr("edits: missing"));
  EXPECT_THAT(problems_of(R"({"edits": {}})").at(0).message(), HasSubstr("edits: must be an array"));
  EXPECT_THAT(problems_of(R"({"edits": [], "version": 2})").at(0).message(),
              HasSubstr("data/seq/edits.json: version: unknown field"));
  EXPECT_TRUE(problems_of(R"({"edits": []})").empty());
}

TEST(EditFileParse, EveryProblemIsListed) {
  std::vector<EditProblem> problems;
  const EditFile f = parse(R"({"edits": [
      {"frame": "0001", "op": "recolor"},
      {"frame": "0001", "op": "merge", "from": 3, "into": 2},
      {"frame": "0001", "op": "fill_polygon", "points": [[1,1]], "label": 2, "extra": true}
    ]})",
                           problems);
  ASSERT_EQ(f.edits.size(), 1u);
  EXPECT_EQ(f.edits[0].index, 1u);
  ASSERT_EQ(problems.size(), 3u) << problems_text(problems);
  EXPECT_EQ(problems[0].describe(),
            "edits[0].op: unknown op 'recolor' (known: reassign, filter_components, "
            "fill_polygon, erase, merge, set_class, mask)");
  EXPECT_THAT(problems[1].describe(), HasSubstr("edits[2].extra"));
  EXPECT_THAT(problems[2].describe(), HasSubstr("edits[2].points"));
  EXPECT_EQ(problems_text(problems),
            problems[0].describe() + "; " + problems[1].describe() + "; " + problems[2].describe());
}

TEST(EditFileRead, UnreadableFileIsAProblem) {
  std::vector<EditProblem> problems;
  read_edit_file("/nonexistent/edits.json", problems);
  ASSERT_EQ(problems.size(), 1u);
  EXPECT_THAT(problems[0].message(), HasSubstr("/nonexistent/edits.json: "));
}

// ---------------------------------------------------------------- against a sequence

std::vector<EditProblem> frame_problems(const std::string& edits_json) {
  std::vector<EditProblem> problems;
  const EditFile f = parse("{\"edits\": [" + edits_json + "]}", problems);
  EXPECT_TRUE(problems.empty()) << problems_text(problems);
  validate_edit_frames(f, {"0000", "0001", "0002", "0003"}, problems);
  return problems;
}

TEST(EditFileValidate, FrameStemMustExist) {
  const auto p = frame_problems(R"({"frame": "0001", "op": "filter_components", "min_size": 5},
      {"frame": "0004", "op": "filter_components", "min_size": 5})");
  ASSERT_EQ(p.size(), 1u);
  EXPECT_THAT(p[0].message(), HasSubstr("data/seq/edits.json: edits[1].frame: frame '0004' is not a frame of the "
                                        "sequence (4 frames: 0000 .. 0003)"));
}

TEST(EditFileValidate, LabelsAboveTheFramesIndexCannotExist) {
  const auto p = frame_problems(R"({"frame": "0001", "op": "reassign", "cluster_at": [1, 1], "label": 2},
      {"frame": "0001", "op": "reassign", "cluster_at": [1, 1], "label": 3},
      {"frame": "0002", "op": "fill_polygon", "points": [[1,1],[5,5],[1,5]], "label": 4},
      {"frame": "0003", "op": "merge", "from": 5, "into": 4})");
  ASSERT_EQ(p.size(), 3u) << problems_text(p);
  EXPECT_THAT(p[0].message(), HasSubstr("edits[1].label: label 3 does not exist in frame 0001 (k = 2: labels 0..2)"));
  EXPECT_THAT(p[1].describe(), HasSubstr("edits[2].label: label 4 does not exist in frame 0002"));
  EXPECT_THAT(p[2].describe(), HasSubstr("edits[3].from: label 5 does not exist in frame 0003"));
}

TEST(EditFileValidate, TheFirstFrameHasNoObjectToFilter) {
  const auto p = frame_problems(R"({"frame": "0000", "op": "filter_components", "min_size": 5})");
  ASSERT_EQ(p.size(), 1u);
  EXPECT_THAT(p[0].describe(), HasSubstr("edits[0].frame: frame 0000 is the first frame"));
}

TEST(EditFileValidate, SetClassOfAnObjectOncePerLabel) {
  const auto p = frame_problems(R"({"op": "set_class", "label": 2, "class": "mug"},
      {"op": "set_class", "label": 5, "class": "box"},
      {"op": "set_class", "label": 2, "class": "cup"})");
  ASSERT_EQ(p.size(), 2u) << problems_text(p);
  EXPECT_THAT(p[0].describe(), HasSubstr("edits[1].label: label 5 is no object of this sequence (objects are 2..4)"));
  EXPECT_THAT(p[1].describe(), HasSubstr("edits[2].label: object 2 already has a class, set by edits[0]"));
}

TEST(EditFileValidate, PixelsInsideTheImage) {
  std::vector<EditProblem> problems;
  const EditFile f = parse(R"({"edits": [
      {"frame": "0001", "op": "reassign", "cluster_at": [39, 29], "label_at": [40, 3]},
      {"frame": "0001", "op": "erase", "points": [[0,0],[39,0],[39,30]]},
      {"frame": "0001", "op": "erase", "cluster_at": [0, 29]}
    ]})",
                           problems);
  ASSERT_TRUE(problems.empty());
  validate_edit_pixels(f, 40, 30, problems);
  ASSERT_EQ(problems.size(), 2u) << problems_text(problems);
  EXPECT_EQ(problems[0].message(),
            "data/seq/edits.json: edits[0].label_at: pixel [40, 3] is outside the 40x30 image (u < 40, v < 30)");
  EXPECT_THAT(problems[1].describe(), HasSubstr("edits[1].points[2]: pixel [39, 30] is outside the 40x30 image"));
}

// ---------------------------------------------------------------- files of a dataset

TEST(EditFileDataset, FirstFrameSizeFromTheHeader) {
  test::TempDir t;
  test::write_sequence(t / "seq", {test::flat(37, 21, 1.0f), test::flat(37, 21, 1.0f)});
  const Discovery d = discover_dataset(t.path());
  ASSERT_EQ(d.sequences.size(), 1u);
  EXPECT_EQ(first_frame_size(d.sequences[0]), std::make_pair(37, 21));
}

TEST(EditFileDataset, CheckSequenceEditsFindsEveryStaticProblem) {
  test::TempDir t;
  test::write_sequence(t / "seq", {test::flat(20, 10, 1.0f), test::flat(20, 10, 1.0f)});
  test::write_text(t / "seq" / "edits.json", R"({"edits": [
      {"frame": "0001", "op": "reassign", "cluster_at": [25, 3], "label": 1},
      {"frame": "0009", "op": "reassign", "cluster_at": [2, 3], "label": 1},
      {"frame": "0001", "op": "fill_polygon", "points": [[0,0],[5,0]], "label": 2}
    ]})");
  const Discovery d = discover_dataset(t.path());
  ASSERT_EQ(d.sequences.size(), 1u);
  const auto problems = check_sequence_edits(d.sequences[0]);
  ASSERT_EQ(problems.size(), 3u) << problems_text(problems);
  EXPECT_THAT(problems[0].describe(), HasSubstr("edits[2].points: a polygon needs at least 3 points"));
  EXPECT_THAT(problems[1].describe(), HasSubstr("edits[1].frame: frame '0009'"));
  EXPECT_THAT(problems[2].describe(), HasSubstr("edits[0].cluster_at: pixel [25, 3] is outside the 20x10 image"));
  for (const auto& p : problems) EXPECT_EQ(p.file, (t / "seq" / "edits.json").string());
  EXPECT_THROW(load_sequence_edits(d.sequences[0]), InputError);
}

TEST(EditFileDataset, OrphanEditFilesOfAnEditsTree) {
  test::TempDir t;
  test::write_sequence(t / "data" / "a" / "s1", {test::flat(4, 4, 1.0f)});
  test::write_sequence(t / "data" / "b", {test::flat(4, 4, 1.0f)});
  test::write_text(t / "edits" / "a" / "s1.json", R"({"edits": []})");
  test::write_text(t / "edits" / "b" / "edits.json", R"({"edits": []})");
  test::write_text(t / "edits" / "a" / "s2.json", R"({"edits": []})");     // no sequence a/s2
  test::write_text(t / "edits" / "c" / "edits.json", R"({"edits": []})");  // no sequence c
  test::write_text(t / "edits" / "README.md", "not an edit file");
  DiscoveryOptions o;
  o.edits_root = t / "edits";
  const Discovery d = discover_dataset(t / "data", o);
  ASSERT_EQ(d.sequences.size(), 2u);
  ASSERT_TRUE(d.sequences[0].edits);
  ASSERT_TRUE(d.sequences[1].edits);
  EXPECT_EQ(orphan_edit_files(t / "edits", d.sequences),
            (std::vector<std::filesystem::path>{t / "edits" / "a" / "s2.json", t / "edits" / "c" / "edits.json"}));
}

// ---------------------------------------------------------------- mask edits and their mask file

namespace fs = std::filesystem;

TEST(RleString, DecodesWhatItEncodesAsPycocotoolsDoes) {
  std::uint32_t seed = 11;
  for (int trial = 0; trial < 200; ++trial) {
    std::vector<std::uint32_t> counts;
    const int n = 1 + trial % 17;
    for (int i = 0; i < n; ++i) {
      seed = seed * 1664525u + 1013904223u;
      counts.push_back(trial % 5 == 0 ? seed : seed % (trial % 3 == 0 ? 70000u : 40u));
    }
    const std::string text = rle_to_string(counts);
    ASSERT_EQ(rle_from_string(text), counts) << text;
    const std::vector<long long> ref = test::decode_counts(text);
    ASSERT_EQ(ref, std::vector<long long>(counts.begin(), counts.end())) << text;
  }
  EXPECT_THAT([] { rle_from_string("03!"); },
              ::testing::ThrowsMessage<std::invalid_argument>(HasSubstr("character 2")));
  EXPECT_THROW(rle_from_string("0o"), std::invalid_argument);     // ends inside a count (0x20 set on the last)
  EXPECT_THROW(rle_from_string("5:5\\"), std::invalid_argument);  // ends inside its fourth count
}

struct MaskFixture {
  test::TempDir t;
  std::vector<std::uint32_t> counts{7, 5, 18};  // 6 x 5 image
  std::string key = mask_key(6, 5, counts);
  fs::path file = t / "edits.json";

  void write(const std::string& masks_text) {
    test::write_text(file, R"({"edits": [{"frame": "0002", "op": "mask", "label": 2, "mask": ")" + key +
                               R"(", "base": "xxh3:0000000000000000"}]})");
    if (!masks_text.empty()) test::write_text(t / "edits.masks", masks_text);
  }
};

TEST(EditFileMask, TheMaskComesFromTheMaskFileBesideTheEditFile) {
  MaskFixture f;
  f.write(mask_file_text({{f.key, StoredMask{6, 5, f.counts}}}));
  EXPECT_EQ(mask_file_of(f.file), f.t / "edits.masks");
  EXPECT_EQ(mask_file_of("DIR/site/seq03.json"), fs::path("DIR/site/seq03.masks"));
  std::vector<EditProblem> problems;
  const EditFile e = read_edit_file(f.file, problems);
  ASSERT_TRUE(problems.empty()) << problems_text(problems);
  ASSERT_EQ(e.edits.size(), 1u);
  const auto* m = std::get_if<MaskEdit>(&e.edits[0].op);
  ASSERT_NE(m, nullptr);
  EXPECT_EQ(m->label, 2);
  EXPECT_EQ(m->width, 6);
  EXPECT_EQ(m->height, 5);
  EXPECT_EQ(m->counts, f.counts);
  EXPECT_EQ(op_name(e.edits[0].op), std::string("mask"));
  // Against frames of another size.
  std::vector<EditProblem> size_problems;
  validate_edit_pixels(e, 8, 5, size_problems);
  ASSERT_EQ(size_problems.size(), 1u);
  EXPECT_THAT(size_problems[0].message(), HasSubstr("edits[0].mask: mask " + f.key + " is 6x5, the frames are 8x5"));
}

TEST(EditFileMask, AMissingOrDamagedMaskIsANamedProblem) {
  {
    MaskFixture f;
    f.write("");
    std::vector<EditProblem> problems;
    const EditFile e = read_edit_file(f.file, problems);
    EXPECT_TRUE(e.edits.empty());
    ASSERT_EQ(problems.size(), 1u);
    EXPECT_THAT(problems[0].message(), HasSubstr("edits[0].mask: its mask file cannot be read"));
    EXPECT_THAT(problems[0].message(), HasSubstr("edits.masks"));
  }
  {
    MaskFixture f;  // a count changed by hand: no longer its name
    f.write(mask_file_text({{f.key, StoredMask{6, 5, {7, 4, 19}}}}));
    std::vector<EditProblem> problems;
    read_edit_file(f.file, problems);
    ASSERT_EQ(problems.size(), 2u) << problems_text(problems);
    EXPECT_THAT(problems[0].message(), HasSubstr("masks." + f.key + ": the mask does not match its name"));
    EXPECT_THAT(problems[1].message(), HasSubstr("edits[0].mask: its mask file"));
  }
  {
    MaskFixture f;  // runs that do not cover the image
    f.write("{\"format\": \"gtbuild masks 1\", \"masks\": {\"" + f.key + "\": {\"size\": [5, 6], \"counts\": \"" +
            rle_to_string({7, 5}) + "\"}}}");
    std::vector<EditProblem> problems;
    read_edit_file(f.file, problems);
    ASSERT_FALSE(problems.empty());
    EXPECT_THAT(problems[0].message(), HasSubstr("the runs cover 12 pixels, the 6x5 image has 30"));
  }
  {
    MaskFixture f;  // the mask file holds other masks only
    f.write(mask_file_text({{mask_key(6, 5, {30}), StoredMask{6, 5, {30}}}}));
    std::vector<EditProblem> problems;
    read_edit_file(f.file, problems);
    ASSERT_EQ(problems.size(), 1u);
    EXPECT_THAT(problems[0].message(), HasSubstr("edits[0].mask: mask " + f.key + " is not in"));
  }
  {
    MaskFixture f;  // not a mask file
    f.write("{\"masks\": []}");
    std::vector<EditProblem> problems;
    read_edit_file(f.file, problems);
    ASSERT_FALSE(problems.empty());
    EXPECT_THAT(problems[0].message(), HasSubstr("not a mask file"));
  }
}

TEST(EditFileMask, FieldsOfTheMaskOp) {
  EXPECT_THAT(only_problem(R"({"frame": "0002", "op": "mask", "label": 2, "base": "xxh3:1"})").describe(),
              HasSubstr("edits[0].mask: missing"));
  EXPECT_THAT(only_problem(R"({"frame": "0002", "op": "mask", "label": 2, "mask": "k"})").describe(),
              HasSubstr("edits[0].base: missing"));
  EXPECT_THAT(
      only_problem(R"({"frame": "0002", "op": "mask", "label": 2, "mask": "k", "base": "b", "points": []})").describe(),
      HasSubstr("edits[0].points: unknown field for op mask"));
  // A label above the frame's k.
  std::vector<EditProblem> problems;
  EditFile f;
  f.file = kFile;
  MaskEdit m;
  m.label = 4;
  f.edits.push_back(Edit{0, "b", m});
  validate_edit_frames(f, {"a", "b", "c"}, problems);
  ASSERT_EQ(problems.size(), 1u);
  EXPECT_THAT(problems[0].describe(), HasSubstr("edits[0].label: label 4 does not exist in frame b (k = 2"));
}

}  // namespace
}  // namespace gtbuild
