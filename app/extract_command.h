// `isopoint extract VOLUME [--iso V | --gradient T] -o points.ply`: a volume's surface as oriented
// points for other tools and for the point methods (paper 001 section 5.2's CT -> points -> PSS
// pipeline). The default samples are the PSS projections of every surface-crossing cell, the same
// samples the SLIM build takes (core/slim_sampler.h); --from-mesh takes the marching-cubes
// vertices of OpenVDB's volumeToMesh instead; --spacing thins either.
#pragma once

#include <ostream>
#include <string>

#include "app/render_command.h"

namespace isopoint {

struct ExtractSettings {
  std::string output;      ///< the .ply file (binary little-endian: x y z nx ny nz value)
  bool fromMesh = false;   ///< marching-cubes vertices instead of the PSS cell samples
  double spacing = 0.0;    ///< > 0: keep no two points closer than this (mm)
  RenderSettings render;   ///< the input, its load options, the surface and the PSS options
};

/// The oriented points of the volume's surface; each point's value is the volume's trilinear value
/// there. Throws UsageError for requests that cannot be met (exit 2), VolumeError or
/// std::runtime_error naming the input and the reason (exit 1).
[[nodiscard]] PointCloud extractSurfacePoints(const ExtractSettings& settings, std::ostream& notes);

/// extractSurfacePoints written atomically to settings.output; prints what was written.
int runExtract(const ExtractSettings& settings, std::ostream& out);

}  // namespace isopoint
