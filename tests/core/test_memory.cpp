#include <gtest/gtest.h>

#include <cstddef>
#include <cstring>
#include <vector>

#include "core/memory.hpp"

#if defined(__GLIBC__)
#include <malloc.h>
#endif

using namespace binpick;

#if defined(__GLIBC__)
// An image-sized buffer freed after RetainFreedMemory stays in the heap as
// free space for the next call, instead of going back to the system.
TEST(RetainFreedMemory, AFreedImageBufferStaysInTheHeap) {
  ASSERT_TRUE(RetainFreedMemory());
  constexpr std::size_t kBytes = 16u << 20;  // a 640 x 480 image of Vec3f is 3.7 MB
  const std::size_t free_before = mallinfo2().fordblks;
  {
    std::vector<unsigned char> buffer(kBytes);
    std::memset(buffer.data(), 1, buffer.size());
    EXPECT_EQ(buffer[kBytes / 2], 1);
  }
  EXPECT_GE(mallinfo2().fordblks, free_before + kBytes / 2);
}
#else
TEST(RetainFreedMemory, DoesNothingWithoutGlibc) { EXPECT_FALSE(RetainFreedMemory()); }
#endif
