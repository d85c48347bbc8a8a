// `pixel`: every valid pixel is its own cluster, i.e. plain Algorithm 1.
#include "methods.hpp"

namespace gtbuild {
namespace {

class PixelClusterer final : public Clusterer {
 public:
  std::string name() const override { return "pixel"; }
  ClusterMap cluster(const FrameView& frame) const override {
    ClusterMap map;
    map.ids = Image<std::int32_t>(frame.valid.width(), frame.valid.height(), ClusterMap::kNoCluster);
    std::int32_t next = 0;
    const std::uint8_t* valid = frame.valid.data();
    std::int32_t* ids = map.ids.data();
    for (std::size_t i = 0; i < frame.valid.size(); ++i)
      if (valid[i]) ids[i] = next++;
    map.count = next;
    return map;
  }
};

}  // namespace

std::unique_ptr<Clusterer> make_pixel_clusterer() { return std::make_unique<PixelClusterer>(); }

}  // namespace gtbuild
