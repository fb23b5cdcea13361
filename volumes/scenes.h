// Getting scenes in: the one entry point for every input isopoint renders. Volumes and point
// clouds are told apart by content and extension.
#pragma once

#include <string>

#include "core/scene.h"
#include "volumes/load.h"

namespace isopoint {

/// Reads `input` as a point cloud when it names one (volumes/points.h isPointInput), as Bezier
/// patches (volumes/patch_files.h isPatchInput), as a SLIM model, else as a volume (loadVolume). The memory budget is checked before anything is allocated, against
/// options.bytesPerVoxel per voxel or bytesPerPoint per point. Throws VolumeError.
[[nodiscard]] Scene loadScene(const std::string& input, const LoadOptions& options, double bytesPerPoint);

}  // namespace isopoint
