// Process-wide settings that only a program's main() may make.
#pragma once

namespace gtbuild {

/// Keep freed image buffers in the heap instead of returning them to the OS:
/// a frame allocates a dozen 0.3-1.2 MB buffers, and glibc's default (mmap for
/// large blocks, trim on free) turns each into fresh page faults. Measured in
/// docs/performance.md (pixel: 33 -> 22 ms per frame). Call once, first thing in main.
void tune_allocator_for_images();

}  // namespace gtbuild
