// NIfTI-1 and NIfTI-2 (.nii, .nii.gz, .hdr + .img[.gz]) with a careful parser of the fixed
// 348- or 540-byte header over zlib: the format is one fixed struct, so a library (libnifti2-dev)
// would add a dependency and a second error path without reading anything more. Every field that
// sizes a read is checked before anything is allocated, and the samples are streamed.
#include <cmath>
#include <cstring>
#include <filesystem>

#include "volumes/formats.h"
#include "volumes/input_file.h"

namespace isopoint {

namespace {

constexpr std::size_t kHeaderSize = 348;

bool endsWith(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() && s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

// Field readers at a byte offset of the header, in the header's byte order.
struct HeaderView {
  const std::uint8_t* bytes;
  bool swap;
  template <class T>
  T at(std::size_t offset) const {
    std::uint8_t b[sizeof(T)];
    std::memcpy(b, bytes + offset, sizeof(T));
    if (swap)
      for (std::size_t i = 0; i < sizeof(T) / 2; ++i) std::swap(b[i], b[sizeof(T) - 1 - i]);
    T v;
    std::memcpy(&v, b, sizeof(T));
    return v;
  }
};

SampleType sampleTypeOf(int datatype, const std::string& path) {
  switch (datatype) {
    case 2: return SampleType::U8;
    case 4: return SampleType::I16;
    case 8: return SampleType::I32;
    case 16: return SampleType::F32;
    case 64: return SampleType::F64;
    case 256: return SampleType::I8;
    case 512: return SampleType::U16;
    case 768: return SampleType::U32;
    default:
      throw VolumeError(path, "NIfTI datatype " + std::to_string(datatype) +
                                  " is not supported (u8, i8, i16, u16, i32, u32, f32, f64)");
  }
}

// Direction columns of a NIfTI quaternion (NIfTI-1 standard, method 2): R from (b, c, d) with
// a = sqrt(1 - b^2 - c^2 - d^2), the k column flipped when qfac = pixdim[0] is -1.
glm::dmat3 quaternionDirections(double b, double c, double d, double qfac) {
  double a = 1.0 - (b * b + c * c + d * d);
  if (a < 1e-7) {  // a 180-degree rotation: (b, c, d) is normalised, a = 0
    const double n = std::sqrt(b * b + c * c + d * d);
    if (n > 0) b /= n, c /= n, d /= n;
    a = 0.0;
  } else {
    a = std::sqrt(a);
  }
  glm::dmat3 r;  // glm is column-major: r[col][row]
  r[0] = {a * a + b * b - c * c - d * d, 2 * b * c + 2 * a * d, 2 * b * d - 2 * a * c};
  r[1] = {2 * b * c - 2 * a * d, a * a + c * c - b * b - d * d, 2 * c * d + 2 * a * b};
  r[2] = {2 * b * d + 2 * a * c, 2 * c * d - 2 * a * b, a * a + d * d - c * c - b * b};
  if (qfac < 0) r[2] = -r[2];
  return r;
}

bool finite3(const glm::dvec3& v) { return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z); }

}  // namespace

ParsedHeader parseNiftiHeader(const std::string& path, const std::uint8_t* bytes, std::size_t size, const std::string& dataPath,
                              bool gzip) {
  if (size < 4) throw VolumeError(path, "too short for a NIfTI header (" + std::to_string(size) + " bytes; empty or truncated)");
  std::int32_t sizeofHdr;
  std::memcpy(&sizeofHdr, bytes, 4);
  const std::int32_t swapped = std::int32_t(__builtin_bswap32(std::uint32_t(sizeofHdr)));
  const bool v2 = sizeofHdr == 540 || swapped == 540;
  if (sizeofHdr != 348 && sizeofHdr != 540 && swapped != 348 && swapped != 540)
    throw VolumeError(path, "not a NIfTI file (sizeof_hdr " + std::to_string(sizeofHdr) + ", expected 348 or 540)");
  const std::size_t headerSize = v2 ? 540 : 348;
  if (size < headerSize)
    throw VolumeError(path, std::string("too short for a ") + (v2 ? "NIfTI-2" : "NIfTI-1") + " header: " + std::to_string(size) +
                                " of " + std::to_string(headerSize) + " bytes (truncated)");
  HeaderView h{bytes, sizeofHdr != std::int32_t(headerSize)};
  ParsedHeader out;
  out.bigEndian = h.swap;
  VolumeHeader& vh = out.header;
  vh.format = v2 ? "NIfTI-2" : "NIfTI-1";
  vh.encoding = gzip ? "gzip" : "raw";
  const std::string magic(reinterpret_cast<const char*>(bytes + (v2 ? 4 : 344)), 3);
  const bool single = magic == (v2 ? "n+2" : "n+1");
  if (!single && magic != (v2 ? "ni2" : "ni1"))
    throw VolumeError(path, "bad " + vh.format + " magic '" + magic + "' (expected " + (v2 ? "n+2 or ni2" : "n+1 or ni1") + ")");
  if (!single && dataPath == path) throw VolumeError(path, "magic '" + magic + "' means a .hdr/.img pair; open the .hdr");
  // Field offsets of the two header layouts.
  const std::int64_t ndim = v2 ? h.at<std::int64_t>(16) : h.at<std::int16_t>(40);
  if (ndim < 1 || ndim > 7) throw VolumeError(path, "dim[0] = " + std::to_string(ndim) + " (must lie in 1..7)");
  std::int64_t dim[3];
  for (int a = 0; a < 3; ++a) {
    dim[a] = a < ndim ? (v2 ? h.at<std::int64_t>(24 + 8 * a) : h.at<std::int16_t>(42 + 2 * a)) : 1;
    if (dim[a] < 1) throw VolumeError(path, "dim[" + std::to_string(a + 1) + "] = " + std::to_string(dim[a]) + " (must be positive)");
  }
  for (int a = 3; a < ndim; ++a) {
    const std::int64_t extra = v2 ? h.at<std::int64_t>(24 + 8 * a) : h.at<std::int16_t>(42 + 2 * a);
    if (extra > 1) {
      vh.notes.push_back("dim[" + std::to_string(a + 1) + "] = " + std::to_string(extra) + ": only the first 3D volume is read");
      break;
    }
  }
  out.type = sampleTypeOf(v2 ? h.at<std::int16_t>(12) : h.at<std::int16_t>(70), path);
  vh.sampleType = sampleTypeName(out.type);
  out.sampleBytes = checkedSampleBytes(path, std::uint64_t(dim[0]), std::uint64_t(dim[1]), std::uint64_t(dim[2]), sampleSize(out.type));
  vh.dims = glm::ivec3(int(dim[0]), int(dim[1]), int(dim[2]));
  auto pixdim = [&](int i) { return v2 ? h.at<double>(104 + 8 * i) : double(h.at<float>(76 + 4 * i)); };
  for (int a = 0; a < 3; ++a) {
    double s = a < ndim ? std::abs(pixdim(a + 1)) : 1.0;
    if (!std::isfinite(s) || !(s > 0))
      throw VolumeError(path, "pixdim[" + std::to_string(a + 1) + "] = " + std::to_string(s) + " (must be finite and positive)");
    vh.spacing[a] = s;
  }
  // scl_slope 0 (or not finite) means no scaling (NIfTI-1 standard).
  const double slope = v2 ? h.at<double>(176) : h.at<float>(112), inter = v2 ? h.at<double>(184) : h.at<float>(116);
  if (std::isfinite(slope) && slope != 0.0 && std::isfinite(inter)) {
    vh.slope = slope;
    vh.intercept = inter;
  }
  const double voxOffset = v2 ? double(h.at<std::int64_t>(168)) : double(h.at<float>(108));
  std::uint64_t offset = 0;
  if (single) {
    if (!std::isfinite(voxOffset) || voxOffset < double(headerSize) || voxOffset > 1e15)
      throw VolumeError(path, "vox_offset " + std::to_string(voxOffset) + " (must be at least " + std::to_string(headerSize) + ")");
    offset = std::uint64_t(voxOffset);
  } else if (std::isfinite(voxOffset) && voxOffset > 0 && voxOffset < 1e15) {
    offset = std::uint64_t(voxOffset);  // a pair's .img may start after a preamble
  }
  // Orientation: the sform (the full affine, as nibabel and ITK read it) when given, else the
  // qform (rigid). The grid is rendered in its own index order with the physical spacing; the
  // directions are kept, reported and written back by `convert`.
  const int qcode = v2 ? h.at<std::int32_t>(344) : h.at<std::int16_t>(252);
  const int scode = v2 ? h.at<std::int32_t>(348) : h.at<std::int16_t>(254);
  auto f = [&](std::size_t off1, std::size_t off2) { return v2 ? h.at<double>(off2) : double(h.at<float>(off1)); };
  static const char* const codes[] = {"unknown", "scanner", "aligned", "Talairach", "MNI", "template"};
  auto codeName = [](int c) { return c >= 0 && c <= 5 ? codes[c] : "other"; };
  auto adopt = [&](const glm::dmat3& dirs, const glm::dvec3& origin, const std::string& source) {
    vh.directions = dirs;
    vh.origin = origin;
    vh.space = "RAS";
    vh.orientationSource = source;
  };
  if (scode > 0) {
    glm::dmat3 dirs;
    glm::dvec3 origin;
    for (int a = 0; a < 3; ++a) dirs[a] = glm::dvec3(f(280 + 4 * a, 400 + 8 * a), f(296 + 4 * a, 432 + 8 * a), f(312 + 4 * a, 464 + 8 * a));
    origin = glm::dvec3(f(292, 424), f(308, 456), f(324, 488));
    bool ok = finite3(origin);
    for (int a = 0; a < 3; ++a) {
      const double len = glm::length(dirs[a]);
      ok = ok && std::isfinite(len) && len > 0;
      if (ok) dirs[a] /= len;
    }
    if (ok) adopt(dirs, origin, std::string("sform (") + codeName(scode) + ")");
    else vh.notes.push_back("the sform is degenerate or not finite: ignored");
  }
  if (vh.space.empty() && qcode > 0) {
    glm::dmat3 dirs = quaternionDirections(f(256, 352), f(260, 360), f(264, 368), pixdim(0) < 0 ? -1.0 : 1.0);
    glm::dvec3 origin(f(268, 376), f(272, 384), f(276, 392));
    if (finite3(dirs[0]) && finite3(dirs[1]) && finite3(dirs[2]) && finite3(origin))
      adopt(dirs, origin, std::string("qform (") + codeName(qcode) + ")");
    else
      vh.notes.push_back("the qform is not finite: ignored");
  }
  DataPart part;
  part.path = dataPath;
  if (dataPath != path) {
    part.owner = path;
    part.role = "its samples file '" + std::filesystem::path(dataPath).filename().string() + "'";
  }
  part.gzip = gzip;
  if (gzip) part.skipDecoded = offset;
  else part.offset = offset;
  part.length = out.sampleBytes;
  out.parts.push_back(part);
  return out;
}

OpenedVolume openNifti(const std::string& path) {
  auto isGzip = [](const std::vector<std::uint8_t>& b) { return b.size() >= 2 && b[0] == 0x1f && b[1] == 0x8b; };
  std::vector<std::uint8_t> header = readFilePrefix(path, 1 << 16);
  const bool gzip = isGzip(header);
  if (gzip) header = gunzip(readFilePrefix(path, 1 << 20), path, 540);
  // A .hdr whose magic says "single file" (n+1, n+2) holds its own samples.
  auto magicAt = [&](std::size_t at, const char* m) { return header.size() >= at + 3 && std::memcmp(header.data() + at, m, 3) == 0; };
  const bool pairMagic = magicAt(344, "ni1") || magicAt(4, "ni2");
  const bool pair = (endsWith(path, ".hdr") || endsWith(path, ".hdr.gz")) && pairMagic;
  std::string dataPath = path;
  bool dataGzip = gzip;
  if (pair) {
    const std::string base = path.substr(0, path.size() - (endsWith(path, ".gz") ? 7 : 4));
    std::error_code ec;
    if (std::filesystem::exists(base + ".img", ec)) dataPath = base + ".img";
    else if (std::filesystem::exists(base + ".img.gz", ec)) dataPath = base + ".img.gz";
    else throw VolumeError(path, "the .img (or .img.gz) beside this .hdr is missing");
    (void)requireRegularFile(dataPath, path, "its samples file '" + std::filesystem::path(dataPath).filename().string() + "'");
    dataGzip = isGzip(readFilePrefix(dataPath, 2));
  }
  return openParsed(parseNiftiHeader(path, header.data(), header.size(), dataPath, dataGzip));
}

}  // namespace isopoint
