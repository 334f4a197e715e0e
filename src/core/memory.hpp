#pragma once
// Process-wide allocator setting for long-running callers of Detect.

namespace binpick {

// Keeps freed heap memory in the process for reuse instead of returning it to
// the operating system. Every detection allocates and frees image-sized
// buffers (depth, normals, masks, voting scratch: megabytes at 640 x 480);
// returned to the system, the next call pays the page faults again: on the
// simulated 640 x 480 bins scene preparation takes 10-16 instead of 4-6 ms,
// and detection plus pick planning of a 25-part bin 10-40 % longer
// (BENCHMARKS.md). With glibc it
// serves allocations up to 256 MiB from the heap (mallopt M_MMAP_THRESHOLD)
// and keeps up to 512 MiB of free heap (M_TRIM_THRESHOLD); elsewhere it does
// nothing. Process-wide, so the library never calls it itself: call it once
// at the start of a program that detects repeatedly (the CLI and the
// benchmarks do). Returns whether the settings were applied.
bool RetainFreedMemory();

}  // namespace binpick
