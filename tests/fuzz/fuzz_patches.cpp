// libFuzzer target: the patch-file parsers on arbitrary bytes (no file is opened). The first byte
// picks the format, the rest is the file.
#include <cmath>
#include <stdexcept>
#include <string>

#include "core/patches.h"
#include "volumes/load.h"
#include "volumes/patch_files.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  static const char* const formats[] = {"bpt", "newell", "rib"};
  const std::string format = formats[data[0] % 3];
  try {
    isopoint::PatchFileInfo info;
    const isopoint::PatchSet set =
        isopoint::parsePatches(format, data + 1, size - 1, "fuzz/input." + format, std::uint64_t(256) << 20, &info);
    // what a parse promises: a valid set of finite control points, as the info describes it
    try {
      isopoint::validatePatchSet(set);
    } catch (const std::invalid_argument&) {
      __builtin_trap();
    }
    if (info.patches != set.patches.size() || info.controlPoints != set.controlPointCount()) __builtin_trap();
    for (const isopoint::BezierPatch& p : set.patches) {
      if (p.degreeU > info.maxDegreeU || p.degreeV > info.maxDegreeV) __builtin_trap();
      for (const glm::dvec3& c : p.control)
        if (!(std::isfinite(c.x) && std::isfinite(c.y) && std::isfinite(c.z))) __builtin_trap();
    }
  } catch (const isopoint::VolumeError&) {
  }
  return 0;
}
