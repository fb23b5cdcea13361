// Page advice for the large per-voxel buffers: huge pages for the ones the fields stage fills,
// and giving back the pages of a buffer whose contents are no longer needed.
#pragma once

#include <cstddef>
#include <vector>

namespace isopoint {

/// Asks the kernel to back the whole pages of [p, p + bytes) with transparent huge pages and
/// faults them in from all cores (Linux with THP in "madvise" mode, Debian's default; a no-op
/// elsewhere and for buffers of a few megabytes, which gain nothing). Contents are unchanged.
void adviseHugePages(void* p, std::size_t bytes);

/// Reserves room for n elements and prepares its pages before the vector's own zeroing touches
/// them: that zeroing of a 256^3 gradient faults 50,000 small pages, 0.6 s on this VM where a
/// fault costs 12 us, against about 20 ms in 2 MiB pages once the memory is warm.
/// Gives the whole pages of [p, p + bytes) back to the kernel (Linux; a no-op elsewhere): resident
/// memory falls at once and the range then reads as zeros. For a buffer its owner is about to
/// free, consumed piece by piece (the volume texture's upload), so its peak is not held whole.
void releasePages(const void* p, std::size_t bytes);

/// Returns the allocator's free memory to the kernel (glibc's malloc_trim; a no-op elsewhere):
/// freed fits and tables otherwise stay resident in its arenas up to a later peak.
void trimHeap();

template <class T>
void reserveHugePages(std::vector<T>& v, std::size_t n) {
  v.reserve(n);
  adviseHugePages(v.data(), v.capacity() * sizeof(T));
}

}  // namespace isopoint
