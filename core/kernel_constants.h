// The kernels' shared constants and bounds (share/shaders/kernel/constants.glsl) as C++
// constexpr values in isopoint::kernel: the same table the shaders compile.
#pragma once

#include <glm/glm.hpp>

namespace isopoint::kernel {
#include "core/kernel_dialect.h"
#include "share/shaders/kernel/constants.glsl"
}  // namespace isopoint::kernel
#undef NB_RADIUS
#include "core/kernel_dialect_end.h"
