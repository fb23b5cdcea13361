// libFuzzer target: the point-file parsers on arbitrary bytes (no file is opened). The first byte
// picks the format, the rest is the file.
#include <cmath>
#include <string>

#include "volumes/load.h"
#include "volumes/points.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  static const char* const formats[] = {"ply", "xyz", "off"};
  const std::string format = formats[data[0] % 3];
  isopoint::PointLoadOptions options;
  options.maxMemory = std::uint64_t(256) << 20;
  try {
    isopoint::PointFileInfo info;
    const isopoint::PointCloud c = isopoint::parsePoints(format, data + 1, size - 1, "fuzz/input." + format, options, &info);
    // what a parse promises: finite positions, unit normals and values one per point, as the header said
    if (c.size() == 0 || info.count != c.size()) __builtin_trap();
    if (!c.normals.empty() && c.normals.size() != c.size()) __builtin_trap();
    if (!c.values.empty() && c.values.size() != c.size()) __builtin_trap();
    if (info.normals != c.hasNormals()) __builtin_trap();
    for (const glm::vec3& p : c.positions)
      if (!(std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z))) __builtin_trap();
    for (const glm::vec3& n : c.normals)
      if (!(std::abs(glm::length(n) - 1.0f) < 1e-5f)) __builtin_trap();
  } catch (const isopoint::VolumeError&) {
  }
  return 0;
}
