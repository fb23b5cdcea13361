// libFuzzer target: the Stanford .conf parser on arbitrary bytes. A parse promises finite
// translations and unit quaternions, one per file named.
#include <cmath>
#include <string>

#include "volumes/load.h"
#include "volumes/registration.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  try {
    const auto t = isopoint::parseRegistration(std::string(reinterpret_cast<const char*>(data), size), "fuzz.conf");
    for (const auto& [file, transform] : t) {
      if (file.empty()) __builtin_trap();
      for (int a = 0; a < 3; ++a)
        if (!std::isfinite(transform.translation[a])) __builtin_trap();
      if (!(std::abs(glm::length(transform.rotation) - 1.0) < 1e-9)) __builtin_trap();
    }
  } catch (const isopoint::VolumeError&) {
  }
  return 0;
}
