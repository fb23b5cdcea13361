#include "volumes/writers.h"

#include <zlib.h>

#include <cctype>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <stdexcept>
#include <vector>

#include "core/atomic_file.h"

namespace isopoint {

namespace {

bool endsWith(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() && std::equal(suffix.rbegin(), suffix.rend(), s.rbegin(),
                                                 [](char a, char b) { return std::tolower(a) == std::tolower(b); });
}

std::string g17(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

std::string vec(const glm::dvec3& v) { return "(" + g17(v.x) + "," + g17(v.y) + "," + g17(v.z) + ")"; }

// Appends the samples (x fastest, little-endian float) to an open file, raw or as a gzip member.
void appendSamples(const Grid& grid, const std::string& path, bool gzip) {
  const char* bytes = reinterpret_cast<const char*>(grid.values.data());
  std::size_t left = grid.values.size() * sizeof(float);
  constexpr std::size_t kChunk = std::size_t(64) << 20;
  if (gzip) {
    gzFile gz = gzopen(path.c_str(), "ab6");
    if (!gz) throw std::runtime_error(path + ": cannot open for writing");
    while (left > 0) {
      const unsigned step = unsigned(std::min(left, kChunk));
      if (gzwrite(gz, bytes, step) != int(step)) {
        gzclose(gz);
        throw std::runtime_error(path + ": cannot write compressed samples (disk full?)");
      }
      bytes += step;
      left -= step;
    }
    if (gzclose(gz) != Z_OK) throw std::runtime_error(path + ": cannot finish the compressed samples (disk full?)");
    return;
  }
  std::ofstream out(path, std::ios::binary | std::ios::app);
  if (!out || !out.write(bytes, std::streamsize(left)) || !out.flush())
    throw std::runtime_error(path + ": cannot write samples (disk full?)");
}

void writeText(const std::string& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  if (!out || !out.write(text.data(), std::streamsize(text.size())) || !out.flush())
    throw std::runtime_error(path + ": cannot write header");
}

// NIfTI quaternion of a rotation (nifti1_io's mat44_to_quatern, with Gram-Schmidt first so a
// sheared grid still gets the nearest rigid qform; the sform keeps the exact affine).
void quaternionOf(glm::dmat3 r, double& qb, double& qc, double& qd, double& qfac) {
  r[0] = glm::normalize(r[0]);
  r[1] = glm::normalize(r[1] - glm::dot(r[1], r[0]) * r[0]);
  r[2] = glm::normalize(r[2] - glm::dot(r[2], r[0]) * r[0] - glm::dot(r[2], r[1]) * r[1]);
  qfac = glm::determinant(r) < 0 ? -1.0 : 1.0;
  if (qfac < 0) r[2] = -r[2];
  auto m = [&](int i, int j) { return r[j][i]; };  // row i, column j
  double a = m(0, 0) + m(1, 1) + m(2, 2) + 1.0, b, c, d;
  if (a > 0.5) {
    a = 0.5 * std::sqrt(a);
    b = 0.25 * (m(2, 1) - m(1, 2)) / a;
    c = 0.25 * (m(0, 2) - m(2, 0)) / a;
    d = 0.25 * (m(1, 0) - m(0, 1)) / a;
  } else {
    const double xd = 1.0 + m(0, 0) - (m(1, 1) + m(2, 2)), yd = 1.0 + m(1, 1) - (m(0, 0) + m(2, 2)),
                 zd = 1.0 + m(2, 2) - (m(0, 0) + m(1, 1));
    if (xd > 1.0) {
      b = 0.5 * std::sqrt(xd);
      c = 0.25 * (m(0, 1) + m(1, 0)) / b;
      d = 0.25 * (m(0, 2) + m(2, 0)) / b;
      a = 0.25 * (m(2, 1) - m(1, 2)) / b;
    } else if (yd > 1.0) {
      c = 0.5 * std::sqrt(yd);
      b = 0.25 * (m(0, 1) + m(1, 0)) / c;
      d = 0.25 * (m(1, 2) + m(2, 1)) / c;
      a = 0.25 * (m(0, 2) - m(2, 0)) / c;
    } else {
      d = 0.5 * std::sqrt(zd);
      b = 0.25 * (m(0, 2) + m(2, 0)) / d;
      c = 0.25 * (m(1, 2) + m(2, 1)) / d;
      a = 0.25 * (m(1, 0) - m(0, 1)) / d;
    }
    if (a < 0) b = -b, c = -c, d = -d;
  }
  qb = b, qc = c, qd = d;
}

template <class T>
void put(std::vector<std::uint8_t>& h, std::size_t offset, T v) {
  std::memcpy(h.data() + offset, &v, sizeof v);
}

}  // namespace

std::string writableFormatOf(const std::string& path) {
  if (endsWith(path, ".nrrd")) return "NRRD";
  if (endsWith(path, ".nii") || endsWith(path, ".nii.gz")) return "NIfTI";
  if (endsWith(path, ".vdb")) return "VDB";
  return "";
}

void writeNrrdFile(const Grid& g, const std::string& path, bool gzip) {
  std::string h = "NRRD0004\n# written by isopoint\ntype: float\ndimension: 3\n";
  h += g.space == "RAS" ? "space: right-anterior-superior\n" : "space dimension: 3\n";
  h += "sizes: " + std::to_string(g.dims.x) + " " + std::to_string(g.dims.y) + " " + std::to_string(g.dims.z) + "\n";
  h += "space directions: " + vec(g.directions[0] * g.spacing.x) + " " + vec(g.directions[1] * g.spacing.y) + " " +
       vec(g.directions[2] * g.spacing.z) + "\n";
  h += "kinds: domain domain domain\nendian: little\n";
  h += std::string("encoding: ") + (gzip ? "gzip" : "raw") + "\n";
  h += "space origin: " + vec(g.origin) + "\n\n";
  writeText(path, h);
  appendSamples(g, path, gzip);
}

void writeNiftiFile(const Grid& g, const std::string& path) {
  // NIfTI-1 unless a dimension needs more than int16 (then NIfTI-2, whose fields are 64-bit).
  const bool v2 = g.dims.x > 32767 || g.dims.y > 32767 || g.dims.z > 32767;
  const std::size_t headerSize = v2 ? 540 : 348, voxOffset = headerSize + 4;  // + the empty extension flag
  std::vector<std::uint8_t> h(voxOffset, 0);
  double qb, qc, qd, qfac;
  quaternionOf(g.directions, qb, qc, qd, qfac);
  glm::dmat3 affine(g.directions[0] * g.spacing.x, g.directions[1] * g.spacing.y, g.directions[2] * g.spacing.z);
  const short code = g.space == "RAS" ? 1 : 2;  // scanner coordinates, else "aligned" (keeps the origin)
  if (!v2) {
    put<std::int32_t>(h, 0, 348);
    put<std::int16_t>(h, 40, 3);
    for (int a = 0; a < 3; ++a) put<std::int16_t>(h, 42 + 2 * a, std::int16_t(g.dims[a]));
    for (int a = 3; a < 7; ++a) put<std::int16_t>(h, 42 + 2 * a, 1);
    put<std::int16_t>(h, 70, 16);  // float32
    put<std::int16_t>(h, 72, 32);
    put<float>(h, 76, float(qfac));
    for (int a = 0; a < 3; ++a) put<float>(h, 80 + 4 * a, float(g.spacing[a]));
    put<float>(h, 108, float(voxOffset));
    put<float>(h, 112, 1.0f);
    h[123] = 2;  // xyzt_units: mm
    put<std::int16_t>(h, 252, code);
    put<std::int16_t>(h, 254, code);
    put<float>(h, 256, float(qb));
    put<float>(h, 260, float(qc));
    put<float>(h, 264, float(qd));
    for (int a = 0; a < 3; ++a) put<float>(h, 268 + 4 * a, float(g.origin[a]));
    for (int row = 0; row < 3; ++row) {
      for (int col = 0; col < 3; ++col) put<float>(h, 280 + 16 * row + 4 * col, float(affine[col][row]));
      put<float>(h, 280 + 16 * row + 12, float(g.origin[row]));
    }
    std::memcpy(h.data() + 344, "n+1\0", 4);
  } else {
    put<std::int32_t>(h, 0, 540);
    std::memcpy(h.data() + 4, "n+2\0\r\n\032\n", 8);
    put<std::int16_t>(h, 12, 16);
    put<std::int16_t>(h, 14, 32);
    put<std::int64_t>(h, 16, 3);
    for (int a = 0; a < 3; ++a) put<std::int64_t>(h, 24 + 8 * a, g.dims[a]);
    for (int a = 3; a < 7; ++a) put<std::int64_t>(h, 24 + 8 * a, 1);
    put<double>(h, 104, qfac);
    for (int a = 0; a < 3; ++a) put<double>(h, 112 + 8 * a, g.spacing[a]);
    put<std::int64_t>(h, 168, std::int64_t(voxOffset));
    put<double>(h, 176, 1.0);
    put<std::int32_t>(h, 344, code);
    put<std::int32_t>(h, 348, code);
    put<double>(h, 352, qb);
    put<double>(h, 360, qc);
    put<double>(h, 368, qd);
    for (int a = 0; a < 3; ++a) put<double>(h, 376 + 8 * a, g.origin[a]);
    for (int row = 0; row < 3; ++row) {
      for (int col = 0; col < 3; ++col) put<double>(h, 400 + 32 * row + 8 * col, affine[col][row]);
      put<double>(h, 400 + 32 * row + 24, g.origin[row]);
    }
    put<std::int32_t>(h, 500, 2);  // xyzt_units: mm
  }
  const bool gzip = endsWith(path, ".gz");
  if (!gzip) {
    writeText(path, std::string(h.begin(), h.end()));
    appendSamples(g, path, false);
    return;
  }
  // .nii.gz: header and samples in one gzip stream.
  gzFile gz = gzopen(path.c_str(), "wb6");
  if (!gz) throw std::runtime_error(path + ": cannot open for writing");
  bool ok = gzwrite(gz, h.data(), unsigned(h.size())) == int(h.size());
  const char* bytes = reinterpret_cast<const char*>(g.values.data());
  std::size_t left = g.values.size() * sizeof(float);
  while (ok && left > 0) {
    const unsigned step = unsigned(std::min<std::size_t>(left, std::size_t(64) << 20));
    ok = gzwrite(gz, bytes, step) == int(step);
    bytes += step;
    left -= step;
  }
  if (gzclose(gz) != Z_OK || !ok) throw std::runtime_error(path + ": cannot write (disk full?)");
}

void writeVolume(const Grid& grid, const std::string& path, const WriteOptions& options) {
  const std::string format = writableFormatOf(path);
  if (format.empty())
    throw std::runtime_error(path + ": cannot write this format (by extension: .nrrd, .nii, .nii.gz, .vdb)");
  PendingFile file(path);
  if (format == "NRRD") writeNrrdFile(grid, file.path(), options.compress);
  else if (format == "NIfTI") writeNiftiFile(grid, file.path());
  else writeVdbFile(grid, file.path(), options.gridName);
  file.commit();
}

void writePointsPly(const PointCloud& cloud, const std::string& path) {
  validatePointCloud(cloud);
  const std::string valueName = cloud.valueName.empty() ? "value" : cloud.valueName;
  for (const char c : valueName)
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '_')) throw std::runtime_error(path + ": the value name '" + valueName + "' is not a PLY property name");
  std::string header = "ply\nformat binary_little_endian 1.0\ncomment written by isopoint\nelement vertex " +
                       std::to_string(cloud.size()) + "\nproperty float x\nproperty float y\nproperty float z\n";
  if (cloud.hasNormals()) header += "property float nx\nproperty float ny\nproperty float nz\n";
  if (cloud.hasValues()) header += "property float " + valueName + "\n";
  header += "end_header\n";
  const std::size_t floats = 3 + (cloud.hasNormals() ? 3 : 0) + (cloud.hasValues() ? 1 : 0);
  std::vector<float> row(floats);
  std::string body;
  body.reserve(cloud.size() * floats * sizeof(float));
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    std::size_t k = 0;
    for (int a = 0; a < 3; ++a) row[k++] = cloud.positions[i][a];
    if (cloud.hasNormals())
      for (int a = 0; a < 3; ++a) row[k++] = cloud.normals[i][a];
    if (cloud.hasValues()) row[k++] = cloud.values[i];
    for (const float f : row) {  // little-endian whatever the host is
      std::uint32_t bits;
      std::memcpy(&bits, &f, sizeof bits);
      for (int b = 0; b < 4; ++b) body.push_back(char((bits >> (8 * b)) & 0xffu));
    }
  }
  PendingFile file(path);
  std::ofstream out(file.path(), std::ios::binary | std::ios::trunc);
  out.write(header.data(), std::streamsize(header.size()));
  out.write(body.data(), std::streamsize(body.size()));
  out.close();
  if (!out) throw std::runtime_error(path + ": cannot write (disk full?)");
  file.commit();
}

}  // namespace isopoint
