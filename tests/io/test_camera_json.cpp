// camera.json (docs/input.md): the depth camera's intrinsics with lens
// distortion, the colour camera and the depth-to-colour extrinsics; each bad
// field is an error naming the file and the field.
#include <gtest/gtest.h>

#include "gtbuild/config/errors.hpp"
#include "gtbuild/io/dataset.hpp"

namespace gtbuild {
namespace {

const char* kFull = R"({
  "fx": 385.2, "fy": 384.9, "cx": 318.9, "cy": 239.1, "depth_scale": 0.001, "width": 640, "height": 480,
  "distortion": {"k1": 0.01, "k2": -0.002, "p1": 0.0003, "p2": -0.0001, "k3": 0.0005},
  "colour": {"width": 1280, "height": 720, "fx": 912.3, "fy": 911.8, "cx": 640.4, "cy": 361.2,
             "distortion": [-0.05, 0.06, 0.0002, -0.0003, -0.02]},
  "depth_to_colour": {"rotation": [[0.99999, -0.0044, 0.0013], [0.0044, 0.99999, 0.0021], [-0.0013, -0.0021, 1.0]],
                      "translation": [0.0148, 0.0002, 0.0003]}
})";

TEST(CameraJson, EveryField) {
  const CameraFile c = parse_camera_file(kFull, "camera.json");
  EXPECT_DOUBLE_EQ(c.depth.fx, 385.2);
  EXPECT_DOUBLE_EQ(c.depth.cy, 239.1);
  EXPECT_EQ(c.depth.width, 640);
  EXPECT_EQ(c.depth.height, 480);
  EXPECT_DOUBLE_EQ(c.depth.distortion.k1, 0.01);
  EXPECT_DOUBLE_EQ(c.depth.distortion.k2, -0.002);
  EXPECT_DOUBLE_EQ(c.depth.distortion.p1, 0.0003);
  EXPECT_DOUBLE_EQ(c.depth.distortion.p2, -0.0001);
  EXPECT_DOUBLE_EQ(c.depth.distortion.k3, 0.0005);
  ASSERT_TRUE(c.colour);
  EXPECT_EQ(c.colour->intrinsics.width, 1280);
  EXPECT_DOUBLE_EQ(c.colour->intrinsics.fx, 912.3);
  // The array form is OpenCV's and ROS's order: k1, k2, p1, p2, k3.
  EXPECT_DOUBLE_EQ(c.colour->intrinsics.distortion.k1, -0.05);
  EXPECT_DOUBLE_EQ(c.colour->intrinsics.distortion.p1, 0.0002);
  EXPECT_DOUBLE_EQ(c.colour->intrinsics.distortion.k3, -0.02);
  EXPECT_DOUBLE_EQ(c.colour->rotation(0, 1), -0.0044);  // rows
  EXPECT_DOUBLE_EQ(c.colour->rotation(1, 0), 0.0044);
  EXPECT_DOUBLE_EQ(c.colour->translation.x(), 0.0148);
  // The intrinsics alone (the SPEC's form) are still a camera.json; no colour camera then.
  const CameraFile plain = parse_camera_file(R"({"fx": 525, "fy": 525, "cx": 319.5, "cy": 239.5})", "camera.json");
  EXPECT_FALSE(plain.colour);
  EXPECT_TRUE(plain.depth.distortion.none());
  EXPECT_EQ(plain.depth.width, 0);
  EXPECT_DOUBLE_EQ(parse_camera_json(kFull, "camera.json").fx, 385.2);
}

std::string error_of(const std::string& text) {
  try {
    parse_camera_file(text, "/data/camera.json");
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), "/data/camera.json");
    return e.reason();
  }
  ADD_FAILURE() << "accepted: " << text;
  return "";
}

TEST(CameraJson, BadFieldsAreNamed) {
  const std::string base = R"("fx": 385, "fy": 385, "cx": 320, "cy": 240, "width": 640, "height": 480)";
  EXPECT_NE(error_of("{" + base + R"(, "distortion": {"k1": 0.1, "K2": 0.0}})").find("'distortion.K2'"),
            std::string::npos);
  EXPECT_NE(error_of("{" + base + R"(, "distortion": [0.1, 0.2]})").find("4 or 5 coefficients"), std::string::npos);
  EXPECT_NE(error_of("{" + base + R"(, "distortion": {"k1": "0.1"}})").find("'distortion.k1' must be a number"),
            std::string::npos);
  EXPECT_NE(error_of(R"({"fx": 385, "fy": 385, "cx": 320, "cy": 240, "distortion": {"k1": 0.1}})").find("width"),
            std::string::npos);
  EXPECT_NE(error_of("{" + base + R"(, "distortion": {"k1": -3.0}})").find("fold"), std::string::npos);
  EXPECT_NE(error_of("{" + base + R"(, "width": 640.5})").find("'width'"), std::string::npos);
  const std::string colour = R"("colour": {"width": 1280, "height": 720, "fx": 900, "fy": 900, "cx": 640, "cy": 360})";
  const std::string ext = R"("depth_to_colour": {"rotation": [[1,0,0],[0,1,0],[0,0,1]], "translation": [0.015, 0, 0]})";
  EXPECT_NE(error_of("{" + base + ", " + colour + "}").find("'colour' needs 'depth_to_colour'"), std::string::npos);
  EXPECT_NE(error_of("{" + base + ", " + ext + "}").find("'depth_to_colour' needs 'colour'"), std::string::npos);
  EXPECT_NO_THROW(parse_camera_file("{" + base + ", " + colour + ", " + ext + "}", "camera.json"));
  EXPECT_NE(error_of("{" + base + R"(, "colour": {"fx": 900, "fy": 900, "cx": 640, "cy": 360}, )" + ext + "}")
                .find("colour.width"),
            std::string::npos);
  EXPECT_NE(error_of("{" + base + R"(, "colour": {"width": 1280, "height": 720, "fx": 900, "fy": 900, "cx": 640}, )" +
                     ext + "}")
                .find("'colour.cy'"),
            std::string::npos);
  EXPECT_NE(error_of("{" + base + ", " + colour +
                     R"(, "depth_to_colour": {"rotation": [[1,0,0],[0,1,0],[0,0,2]], "translation": [0,0,0]}})")
                .find("depth_to_colour.rotation"),
            std::string::npos);
  EXPECT_NE(error_of("{" + base + ", " + colour +
                     R"(, "depth_to_colour": {"rotation": [[1,0,0],[0,1,0],[0,0,1]], "translation": [15, 0, 0]}})")
                .find("depth_to_colour.translation"),
            std::string::npos);
  EXPECT_NE(error_of("{" + base + ", " + colour +
                     R"(, "depth_to_colour": {"rotation": [[1,0,0],[0,1,0]], "translation": [0, 0, 0]}})")
                .find("3 rows of 3"),
            std::string::npos);
  EXPECT_NE(error_of("{" + base + ", " + colour + R"(, "depth_to_colour": {"rotation": [[1,0,0],[0,1,0],[0,0,1]]}})")
                .find("translation"),
            std::string::npos);
  EXPECT_NE(
      error_of(
          "{" + base +
          R"(, "colour": {"width": 1280, "height": 720, "fx": 900, "fy": 900, "cx": 640, "cy": 360, "k1": 0.1}, )" +
          ext + "}")
          .find("'colour.k1'"),
      std::string::npos);
}

}  // namespace
}  // namespace gtbuild
