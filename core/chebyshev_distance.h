// The Chebyshev distance on a lattice of cells to the nearest marked one, which the ray walks use to
// cross empty space in one step: the march's bricks (core/occupancy.h) and the point grid's cells
// (core/point_pss.h).
#pragma once

#include <glm/glm.hpp>

#include <cstdint>
#include <vector>

namespace isopoint {

/// Per cell of a `dims` lattice (x fastest): 0 where `marked` is non-zero, else the Chebyshev
/// distance in cells to the nearest marked cell, found breadth first over the 26 neighbours;
/// `far` for a cell with no marked one nearer than `far` (and for every cell when none is marked).
[[nodiscard]] std::vector<std::int32_t> chebyshevDistances(const glm::ivec3& dims, const std::vector<std::uint8_t>& marked, std::int32_t far);

}  // namespace isopoint
