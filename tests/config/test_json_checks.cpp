// require_integer_range: numbers that no integer field can hold make a
// read-back document unreadable (nlohmann's get<integer>() would cast them:
// undefined behaviour, found by fuzz_coco), everything gtbuild writes passes.
#include <gtest/gtest.h>

#include <string>

#include "gtbuild/config/json_checks.hpp"

namespace gtbuild {
namespace {

std::string reason(const std::string& text) {
  try {
    parse_checked_json(text);
  } catch (const nlohmann::json::out_of_range& e) {
    return e.what();
  }
  return "";
}

TEST(JsonChecks, NumbersBeyondInt64AreRefusedWithTheirPlace) {
  EXPECT_NE(reason(R"({"annotations": [{"id": 1, "image_id": 92233720368547758087}]})").find("/annotations/0/image_id"),
            std::string::npos);
  EXPECT_NE(reason(R"({"a": -1e19})").find("/a"), std::string::npos);
  EXPECT_NE(reason(R"([18446744073709551615])").find("/0"), std::string::npos);  // uint64 max
  EXPECT_NE(reason("9.3e18").find("at /"), std::string::npos);
}

TEST(JsonChecks, OrdinaryDocumentsPass) {
  EXPECT_EQ(reason(R"({"id": 9223372036854775807, "min": -9223372036854775808, "fit": 0.83, "seconds": 1.5e9,
                      "nested": [[{"x": [1, 2.5, -3]}]], "name": "object", "ok": true, "none": null})"),
            "");
}

TEST(JsonChecks, DeepNestingDoesNotExhaustTheStack) {
  // Up to the depth limit the range check walks the document iteratively;
  // deeper documents are refused before they are built (issue 24).
  const int depth = kMaxJsonDepth;
  const std::string text = std::string(depth, '[') + "1e300" + std::string(depth, ']');
  EXPECT_NE(reason(text).find("is out of range"), std::string::npos);
  const std::string deeper = std::string(100000, '[') + "1e300" + std::string(100000, ']');
  EXPECT_THROW(parse_checked_json(deeper), JsonDepthError);
}

}  // namespace
}  // namespace gtbuild
