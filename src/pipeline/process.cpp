#include "gtbuild/pipeline/process.hpp"

#include <malloc.h>

namespace gtbuild {

void tune_allocator_for_images() {
  mallopt(M_MMAP_THRESHOLD, 256 * 1024 * 1024);   // large blocks from the heap, reused
  mallopt(M_TRIM_THRESHOLD, 1024 * 1024 * 1024);  // do not hand freed memory back at once
  mallopt(M_TOP_PAD, 64 * 1024 * 1024);
}

}  // namespace gtbuild
