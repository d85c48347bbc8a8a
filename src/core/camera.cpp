#include "gtbuild/camera.hpp"

#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <string>

namespace gtbuild {

namespace {
std::string shown(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", v);  // never 309 digits
  return buf;
}
}  // namespace

void CameraIntrinsics::validate() const {
  auto positive = [](double v, const char* name) {
    if (!std::isfinite(v) || v <= 0.0)
      throw std::invalid_argument(std::string(name) + " must be a positive finite number, got " + shown(v));
  };
  auto finite = [](double v, const char* name) {
    if (!std::isfinite(v)) throw std::invalid_argument(std::string(name) + " must be finite");
  };
  // Bounds far beyond any real camera, so that every figure derived from them
  // (3D points, areas, the statistics gtbuild writes and reads back) stays finite.
  auto within = [](double v, const char* name, double lo, double hi, const char* unit) {
    if (v < lo || v > hi)
      throw std::invalid_argument(std::string(name) + " must lie in [" + shown(lo) + ", " + shown(hi) + "] " + unit +
                                  ", got " + shown(v));
  };
  positive(fx, "fx");
  within(fx, "fx", kMinFocal, kMaxFocal, "px");
  positive(fy, "fy");
  within(fy, "fy", kMinFocal, kMaxFocal, "px");
  finite(cx, "cx");
  within(cx, "cx", -kMaxPrincipal, kMaxPrincipal, "px");
  finite(cy, "cy");
  within(cy, "cy", -kMaxPrincipal, kMaxPrincipal, "px");
  positive(depth_scale, "depth_scale");
  within(depth_scale, "depth_scale", 0.0, kMaxDepthScale, "m per unit");
}

}  // namespace gtbuild
