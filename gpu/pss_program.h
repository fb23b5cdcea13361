// What every program running the PSS kernel on the voxel lattice shares (the slice passes and the
// lattice probe): its source files, variant defines, uniform interface and uniform values.
#pragma once

#include <string>
#include <utility>
#include <vector>

#include "core/pss.h"
#include "gpu/program.h"
#include "gpu/volume_textures.h"

namespace isopoint::gpu {

/// The kernel sources, in order, that precede a stage's own file (share/shaders/kernel/).
[[nodiscard]] std::vector<std::string> pssKernelFiles();

/// NB_RADIUS (the neighbour arrays' size), SURFACE_GRADIENT and METHOD_CORRECTOR.
[[nodiscard]] std::vector<std::pair<std::string, std::string>> pssDefines(const PssParams& params, const PssConstants& constants,
                                                                         const SurfaceSpec& surface);

/// The lattice provider's and the projection's uniforms.
[[nodiscard]] std::vector<std::string> pssUniformNames();

/// Sets every uniform of pssUniformNames() from the volume, surface and parameters.
void setPssUniforms(Program& program, const VolumeTexture& texture, const Grid& grid, const SurfaceSpec& surface,
                    const PssParams& params, const PssConstants& constants);

}  // namespace isopoint::gpu
