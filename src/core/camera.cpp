#include "gtbuild/camera.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

namespace gtbuild {

void CameraIntrinsics::validate() const {
  auto positive = [](double v, const char* name) {
    if (!std::isfinite(v) || v <= 0.0)
      throw std::invalid_argument(std::string(name) + " must be a positive finite number, got " + std::to_string(v));
  };
  auto finite = [](double v, const char* name) {
    if (!std::isfinite(v)) throw std::invalid_argument(std::string(name) + " must be finite");
  };
  positive(fx, "fx");
  positive(fy, "fy");
  finite(cx, "cx");
  finite(cy, "cy");
  positive(depth_scale, "depth_scale");
}

}  // namespace gtbuild
