// libFuzzer target: the NIfTI-1/2 header parser on arbitrary bytes, gzip-wrapped or not, through
// the bounded gunzip the reader uses for .nii.gz headers.
#include <cmath>

#include "volumes/formats.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  try {
    std::vector<std::uint8_t> bytes(data, data + size);
    if (size >= 2 && data[0] == 0x1f && data[1] == 0x8b) bytes = isopoint::gunzip(bytes, "fuzz/input.nii.gz", 540);
    isopoint::ParsedHeader h = isopoint::parseNiftiHeader("fuzz/input.nii", bytes.data(), bytes.size(), "fuzz/input.img", false);
    for (int a = 0; a < 3; ++a)
      if (!(h.header.spacing[a] > 0) || !std::isfinite(h.header.origin[a])) __builtin_trap();
  } catch (const isopoint::VolumeError&) {
  }
  return 0;
}
