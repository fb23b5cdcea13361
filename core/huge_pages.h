// Transparent huge pages for the large per-voxel buffers the fields stage fills.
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
template <class T>
void reserveHugePages(std::vector<T>& v, std::size_t n) {
  v.reserve(n);
  adviseHugePages(v.data(), v.capacity() * sizeof(T));
}

}  // namespace isopoint
