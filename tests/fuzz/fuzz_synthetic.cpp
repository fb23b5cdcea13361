// libFuzzer target: the `synthetic:` spec parser; small specs are generated too.
#include <string>

#include "volumes/load.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string spec = "synthetic:" + std::string(reinterpret_cast<const char*>(data), size);
  try {
    const glm::ivec3 dims = isopoint::syntheticDims(spec);
    if (dims.x < 4 || dims.x > 1024) __builtin_trap();
    if (dims.x <= 12) {
      isopoint::Grid g = isopoint::makeSynthetic(spec);
      if (g.voxelCount() != std::size_t(dims.x) * dims.y * dims.z) __builtin_trap();
    }
  } catch (const isopoint::VolumeError&) {
  }
  return 0;
}
