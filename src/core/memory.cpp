#include "core/memory.hpp"

#include <cstddef>  // defines __GLIBC__ where glibc is the C library

#if defined(__GLIBC__)
#include <malloc.h>
#endif

namespace binpick {

bool RetainFreedMemory() {
#if defined(__GLIBC__)
  // Allocations up to 256 MiB come from the heap; up to 512 MiB of it stays free.
  const bool mmap_ok = mallopt(M_MMAP_THRESHOLD, 256 * 1024 * 1024) == 1;
  const bool trim_ok = mallopt(M_TRIM_THRESHOLD, 512 * 1024 * 1024) == 1;
  return mmap_ok && trim_ok;
#else
  return false;
#endif
}

}  // namespace binpick
