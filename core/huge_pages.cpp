#include "core/huge_pages.h"

#include <algorithm>
#include <cstdint>

#include <tbb/parallel_for.h>

#if defined(__GLIBC__)
#include <malloc.h>
#endif
#if defined(__linux__)
#include <sys/mman.h>
#include <unistd.h>
#endif

namespace isopoint {

void adviseHugePages([[maybe_unused]] void* p, [[maybe_unused]] std::size_t bytes) {
#if defined(__linux__) && defined(MADV_HUGEPAGE)
  if (bytes < (std::size_t(4) << 20)) return;
  const std::uintptr_t page = std::uintptr_t(sysconf(_SC_PAGESIZE));
  const std::uintptr_t lo = (std::uintptr_t(p) + page - 1) / page * page;
  const std::uintptr_t hi = (std::uintptr_t(p) + bytes) / page * page;
  if (hi <= lo) return;
  // Only hints: where THP is off or the range cannot take it, the pages stay small.
  (void)madvise(reinterpret_cast<void*>(lo), hi - lo, MADV_HUGEPAGE);
#if defined(MADV_POPULATE_WRITE)
  // Fault the pages in from every core before the vector's serial zeroing touches them: on a VM
  // whose host backs freed guest memory lazily, the first touch is the costly part (measured
  // 330 ms serial against 230 ms on two cores for 200 MB, mean of four cold starts). Kernels
  // before 5.14 refuse the advice and the zeroing faults the pages as before.
  const std::uintptr_t chunk = std::uintptr_t(2) << 20;
  tbb::parallel_for(std::uintptr_t(0), (hi - lo + chunk - 1) / chunk, [&](std::uintptr_t c) {
    const std::uintptr_t a = lo + c * chunk, b = std::min(a + chunk, hi);
    (void)madvise(reinterpret_cast<void*>(a), b - a, MADV_POPULATE_WRITE);
  });
#endif
#endif
}

void releasePages([[maybe_unused]] const void* p, [[maybe_unused]] std::size_t bytes) {
#if defined(__linux__)
  const std::uintptr_t page = std::uintptr_t(sysconf(_SC_PAGESIZE));
  const std::uintptr_t lo = (std::uintptr_t(p) + page - 1) / page * page;
  const std::uintptr_t hi = (std::uintptr_t(p) + bytes) / page * page;
  if (hi <= lo) return;
  // Private anonymous pages: MADV_DONTNEED drops them now (posix_madvise's DONTNEED is a no-op in
  // glibc), and a later read maps the zero page.
  (void)madvise(reinterpret_cast<void*>(lo), hi - lo, MADV_DONTNEED);
#endif
}

void trimHeap() {
#if defined(__GLIBC__)
  (void)malloc_trim(0);
#endif
}

}  // namespace isopoint
