// For the .cpp files that run kernels on the CPU: the solver and fit kernels of
// share/shaders/kernel/ compiled as C++ in double, each translation unit with its own private
// copy (an unnamed namespace), the dialect's macros left defined for a kernel struct that follows.
// Such a file ends its kernel block with core/kernel_dialect_end.h. Never include it from a header.
#pragma once

#include "core/kernel_constants.h"

namespace isopoint::kernel {
#include "core/kernel_dialect.h"
namespace {
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wunused-function"
#include "share/shaders/kernel/solvers.glsl"
#include "share/shaders/kernel/fits.glsl"
#include "share/shaders/kernel/crossings.glsl"
#pragma GCC diagnostic pop
}  // namespace
}  // namespace isopoint::kernel
