// Writing results: PNG (shaded RGB) and EXR (RGBA + Z + N + P), always atomically (a temporary
// file in the same folder, then a rename), so a failed run leaves no partial output.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "core/atomic_file.h"
#include "core/camera.h"
#include "core/patient_space.h"
#include "core/ray_extract.h"

namespace isopoint {

/// Writes the shaded image (.png: RGB) or all channels (.exr: R,G,B,A,Z,N.x..z,P.x..z with Z the
/// eye-space depth in mm and P the world position in mm: patient RAS when `patient` is given, with N
/// turned alike); throws std::runtime_error naming the path.
void writeImage(const std::string& path, const std::vector<std::uint8_t>& rgba, const HitImage& hits, const Camera& camera,
                const PatientFrame* patient = nullptr);

/// True when the path ends in .png or .exr (case-insensitive).
[[nodiscard]] bool isSupportedImagePath(const std::string& path);

}  // namespace isopoint
