// gtbuild's loadable modules (lib/gtbuild/*.so): parts whose libraries take
// far longer to load than the rest of the program (PCL's segmentation for
// VCCS, ROS's rosbag_storage with Python and Boost for bag input) live in a
// module that is opened (dlopen) only by a process that needs it
// (docs/performance.md, "Start-up").
//
// Where a module is: lib/gtbuild/ beside the executable (the build tree:
// build/gtbuild and build/lib/gtbuild/) or ../lib/gtbuild/ (an installation,
// PREFIX/bin and PREFIX/lib/gtbuild; the test and benchmark programs in the
// build tree's subdirectories). A module stays loaded once opened
// (RTLD_NODELETE): opening it again costs a lookup.
#pragma once

#include <string>

namespace gtbuild {

/// The files where module `file` is looked for, in order (see above).
std::string module_search_text(const char* file);

/// Symbol `symbol` of module `file`, or nullptr when the module is in none of
/// the places above. Throws std::runtime_error naming the file when it is
/// there but does not load, or has no such symbol (a module of another
/// interface: the symbols carry a version).
void* find_module_symbol(const char* file, const char* symbol);

}  // namespace gtbuild
