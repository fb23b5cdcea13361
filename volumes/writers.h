// Writing grids for other tools: NRRD, NIfTI-1/2 and VDB, chosen by the output's extension.
// Samples are written as 32-bit floats (isopoint's grids are float); spacing, origin, directions
// and patient space go into each format's own fields. Every write goes through a temporary file
// renamed onto the target only when complete.
#pragma once

#include <string>

#include "core/grid.h"
#include "core/point_cloud.h"

namespace isopoint {

struct WriteOptions {
  bool compress = false;         ///< NRRD: gzip encoding (NIfTI: by the .nii.gz name; VDB: always Blosc/zip by OpenVDB)
  std::string gridName = "density";  ///< VDB grid name
};

/// "NRRD", "NIfTI", "VDB" for a path isopoint can write, else "".
[[nodiscard]] std::string writableFormatOf(const std::string& path);
/// Writes `grid` to `path` (.nrrd, .nii, .nii.gz, .vdb); throws std::runtime_error naming the path.
/// Never leaves a partial file: an existing `path` is replaced only by a complete new one.
void writeVolume(const Grid& grid, const std::string& path, const WriteOptions& options = {});

/// Writes a point cloud as binary little-endian PLY (what MeshLab and CloudCompare read): float32
/// x y z, then nx ny nz when it has normals, then its value (named cloud.valueName, else "value")
/// when it has values. Atomic like writeVolume; throws std::runtime_error naming the path.
void writePointsPly(const PointCloud& cloud, const std::string& path);

// Format writers onto an already chosen (temporary) path.
void writeNrrdFile(const Grid& grid, const std::string& path, bool gzip);
void writeNiftiFile(const Grid& grid, const std::string& path);
void writeVdbFile(const Grid& grid, const std::string& path, const std::string& gridName);

}  // namespace isopoint
