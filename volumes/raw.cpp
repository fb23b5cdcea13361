#include <cstring>
#include <fstream>

#include "volumes/formats.h"
#include "volumes/input_file.h"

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

const char* sampleTypeName(SampleType type) {
  switch (type) {
    case SampleType::I8: return "i8";
    case SampleType::U8: return "u8";
    case SampleType::I16: return "i16";
    case SampleType::U16: return "u16";
    case SampleType::I32: return "i32";
    case SampleType::U32: return "u32";
    case SampleType::F32: return "f32";
    case SampleType::F64: return "f64";
  }
  return "?";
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
  std::vector<float> out(count);
  decodeSamplesInto(bytes, count, type, bigEndian, out.data());
  return out;
}

void decodeSamplesInto(const std::uint8_t* bytes, std::size_t count, SampleType type, bool bigEndian, float* out) {
  const bool hostBig = false;  // x86_64 and arm64 Debian are little-endian
  const bool swap = bigEndian != hostBig;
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
}

std::vector<std::uint8_t> readFileBytes(const std::string& path) {
  (void)requireRegularFile(path);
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

std::vector<std::uint8_t> readFilePrefix(const std::string& path, std::size_t limit) {
  (void)requireRegularFile(path);
  std::ifstream in(path, std::ios::binary);
  if (!in) throw VolumeError(path, std::string("cannot open file (") + std::strerror(errno) + ")");
  std::vector<std::uint8_t> data(limit);
  in.read(reinterpret_cast<char*>(data.data()), std::streamsize(limit));
  data.resize(std::size_t(std::max<std::streamsize>(0, in.gcount())));
  return data;
}

std::uint64_t checkedSampleBytes(const std::string& path, std::uint64_t x, std::uint64_t y, std::uint64_t z,
                                 std::size_t sampleBytes) {
  std::uint64_t xy = 0, xyz = 0, bytes = 0;
  if (x == 0 || y == 0 || z == 0) throw VolumeError(path, "a dimension is zero");
  if (__builtin_mul_overflow(x, y, &xy) || __builtin_mul_overflow(xy, z, &xyz) ||
      __builtin_mul_overflow(xyz, std::uint64_t(sampleBytes), &bytes))
    throw VolumeError(path, "dims " + std::to_string(x) + " x " + std::to_string(y) + " x " + std::to_string(z) +
                                " overflow 64 bits: a lying header");
  // Grid keeps dims as int and indexes with size_t: refuse what it cannot address.
  constexpr std::uint64_t kMaxAxis = 1u << 20;
  if (x > kMaxAxis || y > kMaxAxis || z > kMaxAxis)
    throw VolumeError(path, "dims " + std::to_string(x) + " x " + std::to_string(y) + " x " + std::to_string(z) +
                                " exceed " + std::to_string(kMaxAxis) + " voxels along an axis");
  return bytes;
}

SampleType parseRawType(const std::string& path, const std::string& type) {
  static const std::pair<const char*, SampleType> names[] = {
      {"u8", SampleType::U8},   {"i8", SampleType::I8},   {"u16", SampleType::U16}, {"i16", SampleType::I16},
      {"u32", SampleType::U32}, {"i32", SampleType::I32}, {"f32", SampleType::F32}, {"f64", SampleType::F64}};
  if (type.empty()) throw VolumeError(path, "a raw file needs --type u8|i8|u16|i16|u32|i32|f32|f64");
  for (const auto& [name, t] : names)
    if (type == name) return t;
  throw VolumeError(path, "unknown voxel type '" + type + "' (expected u8, i8, u16, i16, u32, i32, f32 or f64)");
}

OpenedVolume openRaw(const std::string& path, const LoadOptions& options) {
  if (!options.dims) throw VolumeError(path, "a raw file needs --dims X,Y,Z (and --type)");
  const SampleType type = parseRawType(path, options.type);
  bool big;
  if (options.endian == "little") big = false;
  else if (options.endian == "big") big = true;
  else throw VolumeError(path, "unknown byte order '" + options.endian + "' (expected little or big)");
  glm::ivec3 d = *options.dims;
  if (d.x <= 0 || d.y <= 0 || d.z <= 0) throw VolumeError(path, "dims must be positive");
  ParsedHeader p;
  p.type = type;
  p.bigEndian = big;
  p.sampleBytes = checkedSampleBytes(path, std::uint64_t(d.x), std::uint64_t(d.y), std::uint64_t(d.z), sampleSize(type));
  (void)requireRegularFile(path);
  std::ifstream in(path, std::ios::binary | std::ios::ate);
  if (!in) throw VolumeError(path, std::string("cannot open file (") + std::strerror(errno) + ")");
  const std::streamoff size = in.tellg();
  if (size < 0) throw VolumeError(path, "cannot read file (is it a directory?)");
  std::uint64_t expected = 0;
  if (__builtin_add_overflow(p.sampleBytes, options.rawOffset, &expected))
    throw VolumeError(path, "file is truncated: --raw-offset " + std::to_string(options.rawOffset) + " lies past any file's end");
  const std::string shape = std::to_string(d.x) + "x" + std::to_string(d.y) + "x" + std::to_string(d.z) + " of " + options.type;
  if (std::uint64_t(size) < expected)
    throw VolumeError(path, "file is truncated: " + std::to_string(size) + " bytes, dims " + shape + " need " +
                                std::to_string(expected));
  if (std::uint64_t(size) > expected)
    throw VolumeError(path, "dims do not match the file size: " + std::to_string(size) + " bytes, dims " + shape + " need " +
                                std::to_string(expected) + " (give --raw-offset for a preamble)");
  p.header.format = "raw";
  p.header.dims = d;
  p.header.sampleType = sampleTypeName(type);
  p.header.spacing = options.spacing.value_or(glm::dvec3(1.0));
  DataPart part;
  part.path = path;
  part.offset = options.rawOffset;
  part.length = p.sampleBytes;
  p.parts.push_back(part);
  return openParsed(std::move(p));
}

}  // namespace isopoint
