// Getting point clouds in: PLY (ASCII and both binary byte orders), XYZ/PWN text, OFF vertices,
// and `synthetic-points:` specs. The readers refuse hostile files the way the volume readers do
// (README "Volumes", hostile input): every count is checked against the bytes present and the
// memory budget before anything is allocated, and only regular files are opened.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "core/point_cloud.h"

namespace isopoint {

/// What a point file's header says (what `isopoint info` prints).
struct PointFileInfo {
  std::string format;                   ///< "PLY binary little-endian", "PLY ASCII", "XYZ", "PWN", "OFF", "synthetic-points", ...
  std::uint64_t count = 0;              ///< points
  std::vector<std::string> properties;  ///< vertex properties as declared, e.g. "x float32", "confidence float32"
  bool normals = false;                 ///< whether the points carry normals
  std::vector<std::string> notes;       ///< e.g. "1 other element skipped (face 69451)", "normals dropped: ..."
};

/// How much a point load may hold.
struct PointLoadOptions {
  std::uint64_t maxMemory = 0;  ///< --max-memory; 0: defaultMemoryBudget()
  double bytesPerPoint = 32.0;  ///< what the caller holds per point (render: positions, normals, GPU copies)
};

/// True when `input` names a point scene: `synthetic-points:...`, a .ply .xyz .pwn .off file
/// (case-insensitive), or a regular file whose first bytes are a PLY ("ply\n"/"ply\r\n") or OFF magic.
[[nodiscard]] bool isPointInput(const std::string& input);
/// Reads the header only (count, properties, normals) without reading the points.
[[nodiscard]] PointFileInfo inspectPoints(const std::string& input, const PointLoadOptions& options);
/// Reads a point file or synthetic-points spec. Throws VolumeError naming the input and the reason.
[[nodiscard]] PointCloud loadPoints(const std::string& input, const PointLoadOptions& options, PointFileInfo* info = nullptr);
/// The pure parser over bytes in memory (what the fuzzer drives): `format` is "ply", "xyz", "pwn"
/// or "off"; `name` is used in messages. Throws VolumeError naming `name` and the reason.
[[nodiscard]] PointCloud parsePoints(const std::string& format, const std::uint8_t* data, std::size_t size,
                                     const std::string& name, const PointLoadOptions& options, PointFileInfo* info = nullptr);
/// `synthetic-points:SHAPE[,n=,count=,sigma=,seed=,normals=exact|none,...]`: points sampled
/// uniformly by area on the surface `synthetic:SHAPE,...` holds, with that shape as truth.
[[nodiscard]] PointCloud makeSyntheticPoints(const std::string& spec);

}  // namespace isopoint
