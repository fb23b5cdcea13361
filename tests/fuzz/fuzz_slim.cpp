// libFuzzer target: the `.slim` parser on arbitrary bytes (no file is opened). The first byte picks
// how the rest is fed: odd, its last 4 bytes are replaced by the CRC-32 of the bytes before them,
// so that mutations reach the record checks behind the checksum (which random bytes almost never
// match); even, the rest is parsed as it is.
#include <zlib.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "volumes/load.h"
#include "volumes/slim_file.h"

namespace {

bool finite(const glm::dvec3& v) { return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z); }

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  std::vector<std::uint8_t> bytes(data + 1, data + size);
  if ((data[0] & 1) && bytes.size() >= 4) {
    const std::size_t body = bytes.size() - 4;
    const std::uint32_t crc = std::uint32_t(crc32_z(0L, bytes.data(), body));
    for (int i = 0; i < 4; ++i) bytes[body + std::size_t(i)] = std::uint8_t(crc >> (8 * i));
  }
  try {
    const isopoint::SlimModel m = isopoint::parseSlim(bytes.data(), bytes.size(), "fuzz/input.slim", std::uint64_t(256) << 20);
    // what a parse promises: surfels, finite numbers, positive radii, orthonormal frames and
    // links that agree both ways with parents before children
    const std::int64_t n = std::int64_t(m.size());
    if (n == 0 || m.degree < 1 || m.degree > 3) __builtin_trap();
    if (!(std::isfinite(m.tErr) && m.tErr >= 0 && std::isfinite(m.alpha) && m.alpha > 0)) __builtin_trap();
    if (m.root < -1 || m.root >= n || (m.root >= 0 && m.surfels[std::size_t(m.root)].parent != -1)) __builtin_trap();
    for (std::int64_t i = 0; i < n; ++i) {
      const isopoint::Surfel& s = m.surfels[std::size_t(i)];
      if (!(finite(s.centre) && finite(s.u) && finite(s.v) && finite(s.n) && std::isfinite(s.radius) && s.radius > 0)) __builtin_trap();
      for (double c : s.coefficients)
        if (!std::isfinite(c)) __builtin_trap();
      for (const glm::dvec3& a : {s.u, s.v, s.n})
        if (!(std::abs(glm::dot(a, a) - 1) <= 1e-6)) __builtin_trap();
      if (!(std::abs(glm::dot(s.u, s.v)) <= 1e-6 && std::abs(glm::dot(s.u, s.n)) <= 1e-6 && std::abs(glm::dot(s.v, s.n)) <= 1e-6))
        __builtin_trap();
      if (s.level < 0 || s.childCount < 0 || s.parent < -1 || s.parent >= i) __builtin_trap();
      if (s.parent >= 0) {
        const isopoint::Surfel& p = m.surfels[std::size_t(s.parent)];
        if (i < p.firstChild || i >= std::int64_t(p.firstChild) + p.childCount) __builtin_trap();
        if (std::int64_t(s.level) != std::int64_t(p.level) + 1) __builtin_trap();
      }
      if (s.childCount > 0 && (s.firstChild <= i || std::int64_t(s.firstChild) + s.childCount > n)) __builtin_trap();
      for (std::int64_t c = s.firstChild; c < std::int64_t(s.firstChild) + s.childCount; ++c)
        if (m.surfels[std::size_t(c)].parent != i) __builtin_trap();
      if (s.leaf && s.childCount > 0) __builtin_trap();
      if (s.cover && s.leaf) __builtin_trap();
    }
    // and the format is canonical: the model encodes to the bytes it came from (a version 1 file
    // to those bytes once the writer's version and checksum are put back to version 1's)
    std::string again = isopoint::encodeSlim(m);
    const std::uint32_t version = std::uint32_t(bytes[8]) | std::uint32_t(bytes[9]) << 8 | std::uint32_t(bytes[10]) << 16 |
                                  std::uint32_t(bytes[11]) << 24;
    if (version == 1) {
      for (int i = 0; i < 4; ++i) again[8 + std::size_t(i)] = char(i == 0 ? 1 : 0);
      const std::size_t body = again.size() - 4;
      const std::uint32_t crc = std::uint32_t(crc32_z(0L, reinterpret_cast<const Bytef*>(again.data()), body));
      for (int i = 0; i < 4; ++i) again[body + std::size_t(i)] = char(std::uint8_t(crc >> (8 * i)));
    }
    if (again.size() != bytes.size() || !std::equal(again.begin(), again.end(), bytes.begin(),
                                                    [](char a, std::uint8_t b) { return std::uint8_t(a) == b; }))
      __builtin_trap();
  } catch (const isopoint::VolumeError&) {
  }
  return 0;
}
