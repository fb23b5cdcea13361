// What every program marching rays through the volume shares (share/shaders/raycast_march.glsl:
// the ray-cast baseline and the PSS's fallback): the brick texture and the march's uniforms.
#pragma once

#include <string>
#include <vector>

#include "core/occupancy.h"
#include "core/raycast.h"
#include "gpu/objects.h"
#include "gpu/program.h"
#include "gpu/volume_textures.h"

namespace isopoint::gpu {

/// Each brick's distance to an occupied one (BrickOccupancy::emptyDistances) as an R8UI 3D texture
/// (the march's uBricks, texture unit 1).
[[nodiscard]] Texture brickTexture(const BrickOccupancy& occupancy);

/// The uniforms raycast_march.glsl declares.
[[nodiscard]] std::vector<std::string> rayMarchUniformNames();

/// The state of a full-screen pass that marches rays and writes its hits' depth: depth test
/// GL_LESS with writes, no blending, the volume on unit 0 and the brick distances on unit 1.
void bindMarchPass(const VolumeTexture& texture, const Texture& bricks);

/// Sets them for an iso-surface of the grid.
void setRayMarchUniforms(Program& program, const VolumeTexture& texture, const Grid& grid, double iso,
                         const BrickOccupancy& occupancy, const RaycastParams& params);

}  // namespace isopoint::gpu
