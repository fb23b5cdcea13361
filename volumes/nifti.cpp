// NIfTI-1 (.nii, .nii.gz, .hdr + .img[.gz]) with a careful parser of the 348-byte header over
// zlib: the format is one fixed struct, so a library (libnifti2-dev) would add a dependency and a
// second error path without reading anything more. Every field that sizes a read is checked
// against the bytes present before anything is allocated.
#include <cmath>
#include <cstring>
#include <filesystem>

#include "volumes/load.h"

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

std::vector<std::uint8_t> readMaybeGzipped(const std::string& path) {
  std::vector<std::uint8_t> bytes = readFileBytes(path);
  if (bytes.size() >= 2 && bytes[0] == 0x1f && bytes[1] == 0x8b) return gunzip(bytes, path);
  return bytes;
}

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

}  // namespace

Grid readNifti(const std::string& path) {
  const bool pair = endsWith(path, ".hdr") || endsWith(path, ".hdr.gz");
  std::vector<std::uint8_t> file = readMaybeGzipped(path);
  if (file.size() < kHeaderSize)
    throw VolumeError(path, "too short for a NIfTI-1 header (" + std::to_string(file.size()) + " of 348 bytes)");
  std::int32_t sizeofHdr;
  std::memcpy(&sizeofHdr, file.data(), 4);
  bool swap = false;
  if (sizeofHdr != 348) {
    std::int32_t swapped = std::int32_t(__builtin_bswap32(std::uint32_t(sizeofHdr)));
    if (swapped == 348) swap = true;
    else if (sizeofHdr == 540 || swapped == 540) throw VolumeError(path, "NIfTI-2 headers are not supported yet (NIfTI-1 only)");
    else throw VolumeError(path, "not a NIfTI-1 file (sizeof_hdr " + std::to_string(sizeofHdr) + ", expected 348)");
  }
  HeaderView h{file.data(), swap};
  const std::string magic(reinterpret_cast<const char*>(file.data() + 344), 3);
  if (magic != "n+1" && magic != "ni1") throw VolumeError(path, "bad NIfTI-1 magic '" + magic + "' (expected n+1 or ni1)");
  const int ndim = h.at<std::int16_t>(40);
  if (ndim < 1 || ndim > 7) throw VolumeError(path, "dim[0] = " + std::to_string(ndim) + " (must lie in 1..7)");
  glm::ivec3 dims(1);
  for (int a = 0; a < 3; ++a) {
    int d = a < ndim ? h.at<std::int16_t>(42 + 2 * a) : 1;
    if (d < 1) throw VolumeError(path, "dim[" + std::to_string(a + 1) + "] = " + std::to_string(d) + " (must be positive)");
    dims[a] = d;
  }
  const SampleType type = sampleTypeOf(h.at<std::int16_t>(70), path);
  glm::dvec3 spacing;
  for (int a = 0; a < 3; ++a) {
    double s = a < ndim ? std::abs(double(h.at<float>(80 + 4 * a))) : 1.0;
    if (!std::isfinite(s) || !(s > 0))
      throw VolumeError(path, "pixdim[" + std::to_string(a + 1) + "] = " + std::to_string(s) + " (must be finite and positive)");
    spacing[a] = s;
  }
  const double slope = h.at<float>(112), inter = h.at<float>(116);
  // The first 3D volume only (dims 4..7 are time, components...): int16 dims keep the product of
  // three below 2^45, so it cannot overflow 64 bits; it is checked against the bytes present.
  const std::uint64_t count = std::uint64_t(dims.x) * std::uint64_t(dims.y) * std::uint64_t(dims.z);
  const std::uint64_t need = count * sampleSize(type);
  std::vector<std::uint8_t> imageFile;
  const std::vector<std::uint8_t>* data = &file;
  std::uint64_t offset = 0;
  std::string dataPath = path;
  if (magic == "n+1") {
    const double voxOffset = h.at<float>(108);
    if (!std::isfinite(voxOffset) || voxOffset < double(kHeaderSize) || voxOffset > 1e15)
      throw VolumeError(path, "vox_offset " + std::to_string(voxOffset) + " (must be at least 348)");
    offset = std::uint64_t(voxOffset);
  } else {
    if (!pair) throw VolumeError(path, "magic 'ni1' means a .hdr/.img pair; open the .hdr");
    std::string base = path.substr(0, path.size() - (endsWith(path, ".gz") ? 7 : 4));
    dataPath = std::filesystem::exists(base + ".img") ? base + ".img" : base + ".img.gz";
    imageFile = readMaybeGzipped(dataPath);
    data = &imageFile;
  }
  if (offset > data->size() || data->size() - offset < need)
    throw VolumeError(dataPath, "truncated: " + std::to_string(dims.x) + "x" + std::to_string(dims.y) + "x" +
                                    std::to_string(dims.z) + " samples need " + std::to_string(need) + " bytes after offset " +
                                    std::to_string(offset) + ", the file has " + std::to_string(data->size()));
  Grid g;
  g.dims = dims;
  g.spacing = spacing;
  g.values = decodeSamples(data->data() + offset, std::size_t(count), type, swap);
  // scl_slope 0 (or not finite) means no scaling (NIfTI-1 standard).
  if (std::isfinite(slope) && slope != 0.0 && std::isfinite(inter) && !(slope == 1.0 && inter == 0.0))
    for (float& v : g.values) v = float(slope * v + inter);
  // kappa and tau are fractions of the value range: the file's finite min and max, as for NRRD.
  auto [lo, hi] = finiteRange(g.values);
  g.nominalMin = lo;
  g.nominalMax = hi;
  // Origin: the qform's offset when a qform is given, else the sform's translation. The grid is
  // rendered in its own index order with the physical spacing (the rotation is not applied).
  if (h.at<std::int16_t>(252) > 0)
    g.origin = glm::dvec3(h.at<float>(268), h.at<float>(272), h.at<float>(276));
  else if (h.at<std::int16_t>(254) > 0)
    g.origin = glm::dvec3(h.at<float>(292), h.at<float>(308), h.at<float>(324));
  if (!std::isfinite(g.origin.x) || !std::isfinite(g.origin.y) || !std::isfinite(g.origin.z)) g.origin = glm::dvec3(0.0);
  return g;
}

}  // namespace isopoint
