#include <cstring>
#include <fstream>

#include "volumes/load.h"

namespace isopoint {

std::size_t sampleSize(SampleType type) {
  switch (type) {
    case SampleType::I8: case SampleType::U8: return 1;
    case SampleType::I16: case SampleType::U16: return 2;
    case SampleType::I32: case SampleType::U32: case SampleType::F32: return 4;
    case SampleType::F64: return 8;
  }
  return 1;
}

namespace {
template <class T>
T load(const std::uint8_t* p, bool swap) {
  std::uint8_t b[sizeof(T)];
  std::memcpy(b, p, sizeof(T));
  if (swap)
    for (std::size_t i = 0; i < sizeof(T) / 2; ++i) std::swap(b[i], b[sizeof(T) - 1 - i]);
  T v;
  std::memcpy(&v, b, sizeof(T));
  return v;
}
}  // namespace

std::vector<float> decodeSamples(const std::uint8_t* bytes, std::size_t count, SampleType type, bool bigEndian) {
  const bool hostBig = false;  // x86_64 and arm64 Debian are little-endian
  const bool swap = bigEndian != hostBig;
  std::vector<float> out(count);
  const std::size_t s = sampleSize(type);
  for (std::size_t i = 0; i < count; ++i) {
    const std::uint8_t* p = bytes + i * s;
    switch (type) {
      case SampleType::I8: out[i] = float(load<std::int8_t>(p, false)); break;
      case SampleType::U8: out[i] = float(*p); break;
      case SampleType::I16: out[i] = float(load<std::int16_t>(p, swap)); break;
      case SampleType::U16: out[i] = float(load<std::uint16_t>(p, swap)); break;
      case SampleType::I32: out[i] = float(load<std::int32_t>(p, swap)); break;
      case SampleType::U32: out[i] = float(load<std::uint32_t>(p, swap)); break;
      case SampleType::F32: out[i] = load<float>(p, swap); break;
      case SampleType::F64: out[i] = float(load<double>(p, swap)); break;
    }
  }
  return out;
}

std::vector<std::uint8_t> readFileBytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw VolumeError(path, std::string("cannot open file (") + std::strerror(errno) + ")");
  in.seekg(0, std::ios::end);
  std::streamoff size = in.tellg();
  if (size < 0) throw VolumeError(path, "cannot read file (is it a directory?)");
  in.seekg(0);
  std::vector<std::uint8_t> data(static_cast<std::size_t>(size));
  if (size > 0 && !in.read(reinterpret_cast<char*>(data.data()), size)) throw VolumeError(path, "cannot read file");
  return data;
}

Grid readRaw(const std::string& path, const LoadOptions& options) {
  if (!options.dims) throw VolumeError(path, "a raw file needs --dims X,Y,Z (and --type)");
  SampleType type;
  if (options.type == "u8") type = SampleType::U8;
  else if (options.type == "u16") type = SampleType::U16;
  else if (options.type == "i16") type = SampleType::I16;
  else if (options.type == "f32") type = SampleType::F32;
  else if (options.type.empty()) throw VolumeError(path, "a raw file needs --type u8|u16|i16|f32");
  else throw VolumeError(path, "unknown voxel type '" + options.type + "' (expected u8, u16, i16 or f32)");
  bool big;
  if (options.endian == "little") big = false;
  else if (options.endian == "big") big = true;
  else throw VolumeError(path, "unknown byte order '" + options.endian + "' (expected little or big)");
  glm::ivec3 d = *options.dims;
  if (d.x <= 0 || d.y <= 0 || d.z <= 0) throw VolumeError(path, "dims must be positive");
  std::vector<std::uint8_t> bytes = readFileBytes(path);
  std::size_t count = std::size_t(d.x) * d.y * d.z;
  std::size_t expected = count * sampleSize(type);
  if (bytes.size() < expected)
    throw VolumeError(path, "file is truncated: " + std::to_string(bytes.size()) + " bytes, dims " + std::to_string(d.x) +
                                "x" + std::to_string(d.y) + "x" + std::to_string(d.z) + " of " + options.type + " need " +
                                std::to_string(expected));
  if (bytes.size() > expected)
    throw VolumeError(path, "dims do not match the file size: " + std::to_string(bytes.size()) + " bytes, dims need " +
                                std::to_string(expected));
  Grid g;
  g.dims = d;
  g.spacing = options.spacing.value_or(glm::dvec3(1.0));
  g.values = decodeSamples(bytes.data(), count, type, big);
  auto [lo, hi] = finiteRange(g.values);
  g.nominalMin = lo;
  g.nominalMax = hi;
  return g;
}

}  // namespace isopoint
