// keep_freed_memory: after it, a large freed block stays with the allocator for the next allocation
// (glibc's default would unmap it and the next one would fault its pages in again).
#include <crownlink/core/allocator.h>

#include <gtest/gtest.h>

#include <cstdlib>
#include <cstring>

#if defined(__GLIBC__)
#include <malloc.h>
#endif

namespace {

constexpr bool kSanitizedAllocator =
#if defined(__SANITIZE_ADDRESS__)
    true;
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
    true;
#else
    false;
#endif
#else
    false;
#endif

}  // namespace

TEST(Allocator, FreedLargeBlocksStayWithTheAllocator) {
#if !defined(__GLIBC__)
  GTEST_SKIP() << "not glibc: keep_freed_memory does nothing here";
#else
  if (kSanitizedAllocator) {
    EXPECT_FALSE(crownlink::keep_freed_memory());
    GTEST_SKIP() << "a sanitizer's allocator: keep_freed_memory does nothing";
  }
  ASSERT_TRUE(crownlink::keep_freed_memory());
  // 16 MiB: above glibc's default mmap threshold (128 KiB at the start of a process, so unmapped when
  // freed), below the 32 MiB set.
  constexpr size_t bytes = size_t{16} << 20;
  const size_t free_before = mallinfo2().fordblks;
  void* block = std::malloc(bytes);
  if (block == nullptr) GTEST_FAIL() << "malloc of 16 MiB failed";
  std::memset(block, 1, bytes);
  std::free(block);
  EXPECT_GE(mallinfo2().fordblks, free_before + bytes) << "the freed block went back to the kernel";
#endif
}
