// The program's version, commit and library versions: the only file compiled
// with them (CMakeLists.txt), so that a new commit recompiles this file alone.
#include "gtbuild/pipeline/build.hpp"

namespace gtbuild {

Provenance provenance() {
  return {GTBUILD_VERSION, GTBUILD_GIT_COMMIT, GTBUILD_PCL_VERSION, GTBUILD_OPENCV_VERSION, GTBUILD_TBB_VERSION};
}

}  // namespace gtbuild
