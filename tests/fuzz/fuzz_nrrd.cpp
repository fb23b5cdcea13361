// libFuzzer target: the NRRD header parser on arbitrary bytes (no file is opened).
#include "volumes/formats.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  try {
    isopoint::ParsedHeader h = isopoint::parseNrrdHeader("fuzz/input.nrrd", data, size);
    // what a parse promises: sample bytes match the dims, the parts share them exactly
    std::uint64_t total = 0;
    for (const isopoint::DataPart& p : h.parts) total += p.length;
    if (total != h.sampleBytes || h.header.dims.x < 1 || h.header.dims.y < 1 || h.header.dims.z < 1) __builtin_trap();
  } catch (const isopoint::VolumeError&) {
  }
  return 0;
}
