// Image is header-only; this unit keeps the explicit instantiations in one place
// so that the common types are compiled once.
#include "gtbuild/core/image.hpp"

namespace gtbuild {
template class Image<float>;
template class Image<std::uint16_t>;
template class Image<std::uint8_t>;
template class Image<std::int32_t>;
template class Image<Rgb>;
}  // namespace gtbuild
