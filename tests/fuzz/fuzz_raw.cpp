// libFuzzer target: raw sample decoding with crop and downsample. The first 12 bytes choose dims
// (1..16 each), the sample type, the byte order, a crop and a downsample factor; the rest are the
// samples, streamed from memory through the same slice reader and assembler as a file.
#include <cmath>

#include "volumes/formats.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace isopoint;
  if (size < 12) return 0;
  const glm::ivec3 dims(1 + data[0] % 16, 1 + data[1] % 16, 1 + data[2] % 16);
  const SampleType type = SampleType(data[3] % 8);
  const bool big = data[4] & 1;
  Sampling sampling;
  sampling.downsample = 1 + data[5] % 5;
  if (data[6] & 1) sampling.crop = VoxelBox{{data[7] % 17, data[8] % 17, data[9] % 17}, {data[10] % 17, data[11] % 17, 16}};
  OpenedVolume v;
  v.header.dims = dims;
  v.slices = decodingSource(openMemory(std::vector<std::uint8_t>(data + 12, data + size), "fuzz/input.raw"), dims, type, big, 1.0, 0.0);
  try {
    Grid g = assembleGrid(v, sampling);
    if (g.dims != sampledDims(dims, sampling) || g.values.size() != g.voxelCount()) __builtin_trap();
  } catch (const VolumeError&) {        // truncated samples
  } catch (const std::invalid_argument&) {  // a crop outside the grid
  }
  return 0;
}
