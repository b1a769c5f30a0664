#include "feature_tracker/memory_policy.h"

#include <cstdlib>  // defines __GLIBC__ on glibc systems

#if defined(__GLIBC__)
#include <malloc.h>
#endif

namespace feature_tracker {

bool retainFreedMemory() {
#if defined(__GLIBC__)
  // Fixed values also switch off glibc's dynamic thresholds, which would return big blocks to the kernel again.
  const bool mmap_ok = mallopt(M_MMAP_THRESHOLD, 16 << 20) == 1;
  const bool trim_ok = mallopt(M_TRIM_THRESHOLD, 128 << 20) == 1;
  return mmap_ok && trim_ok;
#else
  return false;
#endif
}

}  // namespace feature_tracker
