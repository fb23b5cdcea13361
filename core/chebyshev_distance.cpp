#include "core/chebyshev_distance.h"

namespace isopoint {

std::vector<std::int32_t> chebyshevDistances(const glm::ivec3& dims, const std::vector<std::uint8_t>& marked, std::int32_t far) {
  std::vector<std::int32_t> distance(marked.size(), far);
  std::vector<std::int32_t> frontier, next;
  for (std::size_t c = 0; c < marked.size(); ++c)
    if (marked[c]) {
      distance[c] = 0;
      frontier.push_back(std::int32_t(c));
    }
  // Each ring of the breadth-first search is one step of Chebyshev distance further out.
  const std::size_t row = std::size_t(dims.x), slice = row * std::size_t(dims.y);
  for (std::int32_t d = 1; d < far && !frontier.empty(); ++d) {
    next.clear();
    for (const std::int32_t c : frontier) {
      const int x = int(std::size_t(c) % row), y = int(std::size_t(c) / row % std::size_t(dims.y)), z = int(std::size_t(c) / slice);
      for (int dz = -1; dz <= 1; ++dz)
        for (int dy = -1; dy <= 1; ++dy)
          for (int dx = -1; dx <= 1; ++dx) {
            const int nx = x + dx, ny = y + dy, nz = z + dz;
            if (nx < 0 || ny < 0 || nz < 0 || nx >= dims.x || ny >= dims.y || nz >= dims.z) continue;
            const std::size_t n = std::size_t(nz) * slice + std::size_t(ny) * row + std::size_t(nx);
            if (distance[n] != far) continue;
            distance[n] = d;
            next.push_back(std::int32_t(n));
          }
    }
    frontier.swap(next);
  }
  return distance;
}

}  // namespace isopoint
