// libFuzzer target: the MetaImage header parser on arbitrary bytes (no file is opened).
#include "volumes/formats.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  try {
    isopoint::ParsedHeader h = isopoint::parseMetaImageHeader("fuzz/input.mha", data, size);
    if (h.parts.size() != 1 || h.parts[0].length != h.sampleBytes || h.header.dims.x < 1 || h.header.dims.y < 1 || h.header.dims.z < 1) __builtin_trap();
    for (int a = 0; a < 3; ++a)
      if (!(h.header.spacing[a] > 0)) __builtin_trap();
  } catch (const isopoint::VolumeError&) {
  }
  return 0;
}
