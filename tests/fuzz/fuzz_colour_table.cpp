// libFuzzer target: the label colour table parser on arbitrary bytes. A parse promises colours
// in [0, 1] for every label it holds.
#include <string>

#include "volumes/colour_table.h"
#include "volumes/load.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  try {
    const isopoint::LabelPalette p = isopoint::parseColourTable(std::string(reinterpret_cast<const char*>(data), size), "fuzz.txt");
    if (p.size() == 0) __builtin_trap();
    for (std::int64_t label : {0, 1, 2, 17, 255}) {
      const glm::vec3 c = p.colour(label);
      for (int a = 0; a < 3; ++a)
        if (!(c[a] >= 0.0f && c[a] <= 1.0f)) __builtin_trap();
    }
  } catch (const isopoint::VolumeError&) {
  }
  return 0;
}
