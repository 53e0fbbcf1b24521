#include <crownlink/core/allocator.h>

#include <cstdlib>  // first: on glibc it defines __GLIBC__, tested below

#if defined(__GLIBC__)
#include <malloc.h>
#endif

namespace crownlink {

bool keep_freed_memory() {
#if defined(__SANITIZE_ADDRESS__)
  return false;  // ASan's allocator replaces glibc's and ignores mallopt
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
  return false;
#endif
#endif
#if defined(__GLIBC__)
  // mallopt returns 1 on success. The values are fixed on purpose: setting any of them turns glibc's
  // adaptive thresholds off.
  const bool mmap_ok = mallopt(M_MMAP_THRESHOLD, 32 << 20) == 1;  // glibc's largest adaptive value
  const bool trim_ok = mallopt(M_TRIM_THRESHOLD, 1 << 30) == 1;
  const bool pad_ok = mallopt(M_TOP_PAD, 64 << 20) == 1;  // grow the heap in steps of 64 MiB
  return mmap_ok && trim_ok && pad_ok;
#else
  return false;
#endif
}

}  // namespace crownlink
