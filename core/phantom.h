// The embedded demo: a CT-like 3D head phantom (Shepp–Logan ellipsoids of Kak & Slaney) in
// Hounsfield-like units, so that isopoint shows a skull-like surface with no data file at all.
#pragma once

#include <glm/glm.hpp>

namespace isopoint {

/// Hounsfield-like value of the head phantom at x in [-1,1]^3 (z up, -y towards the face):
/// 1000 (rho - 1) with rho the sum of the ellipsoid densities of Kak & Slaney's 3D Shepp–Logan
/// phantom, each edge blurred as Phi(-sd / blur) (sd and blur in the same normalised units).
/// Changed from Kak & Slaney (documented in README): the skull is thickened to 0.06 so that it
/// survives the blur at 128^3, and two orbits and a nasal aperture are cut into it.
[[nodiscard]] double headPhantomHU(const glm::dvec3& x, double blur);

/// The iso-value (HU) at which the phantom's skull is rendered by default.
inline constexpr double kPhantomBoneIso = 400.0;

}  // namespace isopoint
