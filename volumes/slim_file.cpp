// The `.slim` layout of share/slim_format.md. Every field is encoded and decoded byte by byte in
// little-endian order, so the file is the same on any host and no struct padding reaches it.
#include "volumes/slim_file.h"

#include <zlib.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <limits>
#include <new>
#include <stdexcept>
#include <vector>

#include "core/atomic_file.h"
#include "volumes/input_file.h"
#include "volumes/load.h"

namespace isopoint {

namespace {

constexpr char kMagic[8] = {'I', 'S', 'O', 'S', 'L', 'I', 'M', '\0'};
// Header offsets (share/slim_format.md, "Header").
constexpr std::size_t kVersionAt = 8, kHeaderSizeAt = 12, kDegreeAt = 16, kRootAt = 20, kCountAt = 24, kTErrAt = 32,
                      kAlphaAt = 40;
/// How far a frame may be from orthonormal (dot products against 0 and 1).
constexpr double kFrameTolerance = 1e-6;

// --- little-endian bytes ---------------------------------------------------------------------

void putU32(std::string& out, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) out.push_back(char((v >> (8 * i)) & 0xff));
}
void putU64(std::string& out, std::uint64_t v) {
  for (int i = 0; i < 8; ++i) out.push_back(char((v >> (8 * i)) & 0xff));
}
void putF64(std::string& out, double v) {
  std::uint64_t bits = 0;
  std::memcpy(&bits, &v, sizeof bits);
  putU64(out, bits);
}
void putVec(std::string& out, const glm::dvec3& v) {
  putF64(out, v.x);
  putF64(out, v.y);
  putF64(out, v.z);
}

std::uint32_t getU32(const std::uint8_t* p) {
  return std::uint32_t(p[0]) | std::uint32_t(p[1]) << 8 | std::uint32_t(p[2]) << 16 | std::uint32_t(p[3]) << 24;
}
std::int32_t getI32(const std::uint8_t* p) {
  const std::uint32_t bits = getU32(p);
  std::int32_t v = 0;
  std::memcpy(&v, &bits, sizeof v);
  return v;
}
std::uint64_t getU64(const std::uint8_t* p) { return std::uint64_t(getU32(p)) | std::uint64_t(getU32(p + 4)) << 32; }
double getF64(const std::uint8_t* p) {
  const std::uint64_t bits = getU64(p);
  double v = 0;
  std::memcpy(&v, &bits, sizeof v);
  return v;
}
glm::dvec3 getVec(const std::uint8_t* p) { return {getF64(p), getF64(p + 8), getF64(p + 16)}; }

/// CRC-32 (zlib's, the IEEE polynomial) of `size` bytes.
std::uint32_t checksum(const std::uint8_t* data, std::size_t size) {
  return std::uint32_t(crc32_z(crc32_z(0L, Z_NULL, 0), data, size));
}

std::string number(double v) {
  char b[40];
  std::snprintf(b, sizeof b, "%.17g", v);
  return b;
}

// --- the model's invariants ------------------------------------------------------------------

bool finite(const glm::dvec3& v) { return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z); }

/// Why surfel `s` cannot stand alone (numbers, frame, counts), or empty.
std::string surfelProblem(const Surfel& s, int degree) {
  if (!finite(s.centre)) return "its centre is not finite";
  if (!finite(s.u) || !finite(s.v) || !finite(s.n)) return "its frame is not finite";
  if (!(std::isfinite(s.radius) && s.radius > 0)) return "radius " + number(s.radius) + " is not a positive finite number";
  const int used = slimCoefficientCount(degree);
  for (int k = 0; k < kSlimMaxCoefficients; ++k) {
    if (k < used && !std::isfinite(s.coefficients[k])) return "coefficient " + std::to_string(k) + " is not finite";
    // A degree-d file stores only the first slimCoefficientCount(d): others would not come back.
    if (k >= used && s.coefficients[k] != 0.0)
      return "coefficient " + std::to_string(k) + " is not zero, but degree " + std::to_string(degree) + " has " +
             std::to_string(used);
  }
  const double lengths[] = {glm::dot(s.u, s.u), glm::dot(s.v, s.v), glm::dot(s.n, s.n)};
  const double crossings[] = {glm::dot(s.u, s.v), glm::dot(s.u, s.n), glm::dot(s.v, s.n)};
  for (double l : lengths)
    if (!(std::abs(l - 1.0) <= kFrameTolerance)) return "its frame (u, v, n) is not orthonormal: a squared length is " + number(l);
  for (double c : crossings)
    if (!(std::abs(c) <= kFrameTolerance)) return "its frame (u, v, n) is not orthonormal: two axes have dot product " + number(c);
  if (!(glm::dot(glm::cross(s.u, s.v), s.n) > 0)) return "its frame (u, v, n) is left-handed (n is -(u x v))";
  if (s.level < 0) return "level " + std::to_string(s.level) + " is negative";
  if (s.childCount < 0) return "child count " + std::to_string(s.childCount) + " is negative";
  if (s.leaf && s.childCount > 0) return "it is marked a leaf but has " + std::to_string(s.childCount) + " children";
  if (s.cover && s.leaf) return "it is marked both a leaf and a cover";
  return "";
}

/// Why `model` is not one the format can hold, or empty: the checks of share/slim_format.md,
/// "What a reader checks". The first pass looks at each surfel and the indices it holds; the
/// second at the links between surfels. Each surfel's parent comes before it, so the links cannot
/// form a cycle, and each child a range claims must name that parent back, so the ranges are
/// disjoint and the second pass is linear in the surfel count.
std::string modelProblem(const SlimModel& m) {
  if (m.degree < 1 || m.degree > 3) return "degree " + std::to_string(m.degree) + " is not 1, 2 or 3";
  if (!(std::isfinite(m.tErr) && m.tErr >= 0)) return "T_err " + number(m.tErr) + " is not a finite number >= 0";
  if (!(std::isfinite(m.alpha) && m.alpha > 0)) return "alpha " + number(m.alpha) + " is not a positive finite number";
  if (m.surfels.empty()) return "no surfels";
  if (m.surfels.size() > std::size_t(std::numeric_limits<std::int32_t>::max()))
    return std::to_string(m.surfels.size()) + " surfels, more than 32-bit indices can name";
  const std::int64_t n = std::int64_t(m.surfels.size());
  if (m.root < -1 || m.root >= n)
    return "root index " + std::to_string(m.root) + " is not -1 or a surfel (0.." + std::to_string(n - 1) + ")";
  for (std::int64_t i = 0; i < n; ++i) {
    const Surfel& s = m.surfels[std::size_t(i)];
    const std::string at = "surfel " + std::to_string(i) + ": ";
    const std::string own = surfelProblem(s, m.degree);
    if (!own.empty()) return at + own;
    const std::int32_t before = i > 0 ? m.surfels[std::size_t(i - 1)].level : 0;
    if (s.level < before)
      return at + "level " + std::to_string(s.level) + " after level " + std::to_string(before) + " (surfels are ordered by level)";
    if (s.parent < -1 || s.parent >= n) return at + "parent index " + std::to_string(s.parent) + " is out of range";
    if (s.parent >= i)
      return at + "parent " + std::to_string(s.parent) + " is not before it (a cycle, or parents after their children)";
    if (s.parent == -1 && m.root >= 0 && i != m.root)
      return at + "no parent, but the model's root is surfel " + std::to_string(m.root) + " (all descend from it)";
    if (s.parent != -1 && i == m.root) return at + "the model's root has parent " + std::to_string(s.parent);
    if (i == m.root && s.level != 0) return at + "the root's level is " + std::to_string(s.level) + ", not 0";
    if (s.childCount == 0 && s.firstChild != -1)
      return at + "no children but first child " + std::to_string(s.firstChild) + " (not -1)";
    const std::int64_t end = std::int64_t(s.firstChild) + s.childCount;
    if (s.childCount > 0 && (s.firstChild <= i || end > n))
      return at + "children " + std::to_string(s.firstChild) + ".." + std::to_string(end - 1) + " are out of range (after it, below " +
             std::to_string(n) + ")";
  }
  for (std::int64_t i = 0; i < n; ++i) {
    const Surfel& s = m.surfels[std::size_t(i)];
    const std::string at = "surfel " + std::to_string(i) + ": ";
    for (std::int64_t c = s.firstChild; c < std::int64_t(s.firstChild) + s.childCount; ++c)
      if (m.surfels[std::size_t(c)].parent != i)
        return at + "child " + std::to_string(c) + " names parent " + std::to_string(m.surfels[std::size_t(c)].parent) +
               ", not this surfel";
    if (s.parent == -1) continue;
    const Surfel& p = m.surfels[std::size_t(s.parent)];
    if (std::int64_t(s.level) != std::int64_t(p.level) + 1)
      return at + "level " + std::to_string(s.level) + " under parent " + std::to_string(s.parent) + " of level " +
             std::to_string(p.level) + " (a child is one level below its parent)";
    if (i < p.firstChild || i >= std::int64_t(p.firstChild) + p.childCount)
      return at + "not among the children of its parent " + std::to_string(s.parent);
  }
  return "";
}

// --- reading -------------------------------------------------------------------------------------

/// What the header says, checked against the bytes present and the budget.
struct SlimHeader {
  std::uint32_t version = 0;
  int degree = 0;
  std::int32_t root = -1;
  std::uint64_t count = 0;
  double tErr = 0, alpha = 0;
};

/// Reads and checks the header from `head` (the file's first min(size, kSlimHeaderBytes) bytes)
/// for a file of `size` bytes, before anything the count sizes is allocated or read.
SlimHeader readHeader(const std::uint8_t* head, std::size_t headSize, std::uint64_t size, const std::string& name,
                      std::uint64_t maxMemory) {
  if (size == 0) throw VolumeError(name, "empty (0 bytes)");
  if (std::memcmp(head, kMagic, std::min(headSize, sizeof kMagic)) != 0)
    throw VolumeError(name, "not a .slim file (it does not start with the magic \"ISOSLIM\\0\")");
  if (size < kSlimHeaderBytes)
    throw VolumeError(name, "truncated: " + std::to_string(size) + " bytes, the header alone has " + std::to_string(kSlimHeaderBytes));
  SlimHeader h;
  h.version = getU32(head + kVersionAt);
  if (h.version != 1 && h.version != kSlimFormatVersion)
    throw VolumeError(name, "unsupported .slim version " + std::to_string(h.version) + " (this build reads versions 1 and " +
                                std::to_string(kSlimFormatVersion) + ")");
  const std::uint32_t headerSize = getU32(head + kHeaderSizeAt);
  if (headerSize != kSlimHeaderBytes)
    throw VolumeError(name, "header size " + std::to_string(headerSize) + ", but versions 1 and 2 have " + std::to_string(kSlimHeaderBytes));
  const std::uint32_t degree = getU32(head + kDegreeAt);
  if (degree < 1 || degree > 3) throw VolumeError(name, "degree " + std::to_string(degree) + " is not 1, 2 or 3");
  h.degree = int(degree);
  h.root = getI32(head + kRootAt);
  h.count = getU64(head + kCountAt);
  h.tErr = getF64(head + kTErrAt);
  h.alpha = getF64(head + kAlphaAt);
  if (h.count == 0) throw VolumeError(name, "no surfels (the count is 0)");
  if (h.count > std::uint64_t(std::numeric_limits<std::int32_t>::max()))
    throw VolumeError(name, "a lying count: " + std::to_string(h.count) + " surfels, more than 32-bit indices can name");
  // count < 2^31 and a record < 2^8 bytes: the product cannot overflow.
  const std::uint64_t record = slimRecordBytes(h.degree);
  const std::uint64_t expected = kSlimHeaderBytes + h.count * record + kSlimChecksumBytes;
  if (size < expected)
    throw VolumeError(name, "truncated or a lying count: " + std::to_string(h.count) + " surfels of " + std::to_string(record) +
                                " bytes need a file of " + std::to_string(expected) + " bytes, it has " + std::to_string(size));
  if (size > expected)
    throw VolumeError(name, std::to_string(size - expected) + " trailing bytes after the checksum (" + std::to_string(h.count) +
                                " surfels make a file of " + std::to_string(expected) + " bytes)");
  const std::uint64_t budget = maxMemory ? maxMemory : defaultMemoryBudget();
  const double need = double(h.count) * double(sizeof(Surfel)) + double(size);
  if (need > double(budget))
    throw VolumeError(name, "needs " + formatBytes(need) + " (" + std::to_string(h.count) + " surfels at " +
                                std::to_string(sizeof(Surfel)) + " bytes each, plus the " + formatBytes(double(size)) +
                                " file held while reading), more than the memory budget of " + formatBytes(double(budget)) +
                                " (--max-memory)");
  return h;
}

/// Decodes record `p` of a model of `degree`; the flags that exist only on disk are checked here.
Surfel decodeSurfel(const std::uint8_t* p, int degree, std::uint32_t version, std::uint64_t index, const std::string& name) {
  Surfel s;
  s.centre = getVec(p);
  s.u = getVec(p + 24);
  s.v = getVec(p + 48);
  s.n = getVec(p + 72);
  s.radius = getF64(p + 96);
  const int used = slimCoefficientCount(degree);
  for (int k = 0; k < used; ++k) s.coefficients[std::size_t(k)] = getF64(p + 104 + 8 * k);
  const std::uint8_t* q = p + 104 + 8 * used;
  s.level = getI32(q);
  s.parent = getI32(q + 4);
  s.firstChild = getI32(q + 8);
  s.childCount = getI32(q + 12);
  const std::uint32_t leaf = getU32(q + 16), flags = getU32(q + 20);
  if (leaf > 1) throw VolumeError(name, "surfel " + std::to_string(index) + ": leaf flag " + std::to_string(leaf) + " is not 0 or 1");
  // Version 1's reserved word is 0; version 2's holds the flags, bit 0 the cover flag.
  if (flags > (version >= 2 ? 1u : 0u))
    throw VolumeError(name, "surfel " + std::to_string(index) + ": " + (version >= 2 ? "flags " : "reserved field ") +
                                std::to_string(flags) + (version >= 2 ? " has bits other than the cover flag" : " is not 0"));
  s.leaf = leaf == 1;
  s.cover = flags == 1;
  return s;
}

bool endsWithNoCase(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() && std::equal(suffix.rbegin(), suffix.rend(), s.rbegin(), [](char a, char b) {
           return std::tolower(static_cast<unsigned char>(a)) == std::tolower(static_cast<unsigned char>(b));
         });
}

/// At most `limit` bytes from the start of `path` (which requireRegularFile has passed).
std::vector<std::uint8_t> readPrefix(const std::string& path, std::size_t limit) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw VolumeError(path, std::string("cannot open file (") + std::strerror(errno) + ")");
  std::vector<std::uint8_t> bytes(limit);
  in.read(reinterpret_cast<char*>(bytes.data()), std::streamsize(limit));
  bytes.resize(std::size_t(std::max<std::streamsize>(0, in.gcount())));
  return bytes;
}

}  // namespace

std::string encodeSlim(const SlimModel& model) {
  const std::string problem = modelProblem(model);
  if (!problem.empty()) throw std::invalid_argument("not a model a .slim file can hold: " + problem);
  std::string out;
  out.reserve(kSlimHeaderBytes + model.size() * slimRecordBytes(model.degree) + kSlimChecksumBytes);
  out.append(kMagic, sizeof kMagic);
  putU32(out, kSlimFormatVersion);
  putU32(out, std::uint32_t(kSlimHeaderBytes));
  putU32(out, std::uint32_t(model.degree));
  putU32(out, std::uint32_t(model.root));
  putU64(out, model.size());
  putF64(out, model.tErr);
  putF64(out, model.alpha);
  const int used = slimCoefficientCount(model.degree);
  for (const Surfel& s : model.surfels) {
    putVec(out, s.centre);
    putVec(out, s.u);
    putVec(out, s.v);
    putVec(out, s.n);
    putF64(out, s.radius);
    for (int k = 0; k < used; ++k) putF64(out, s.coefficients[std::size_t(k)]);
    putU32(out, std::uint32_t(s.level));
    putU32(out, std::uint32_t(s.parent));
    putU32(out, std::uint32_t(s.firstChild));
    putU32(out, std::uint32_t(s.childCount));
    putU32(out, s.leaf ? 1 : 0);
    putU32(out, s.cover ? 1 : 0);  // the flags
  }
  putU32(out, checksum(reinterpret_cast<const std::uint8_t*>(out.data()), out.size()));
  return out;
}

void writeSlim(const SlimModel& model, const std::string& path) {
  std::string bytes;
  try {
    bytes = encodeSlim(model);
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(path + ": " + e.what());
  }
  writeFileAtomically(path, bytes);
}

SlimModel parseSlim(const std::uint8_t* data, std::size_t size, const std::string& name, std::uint64_t maxMemory) {
  const SlimHeader h = readHeader(data, std::min(size, kSlimHeaderBytes), size, name, maxMemory);
  const std::size_t body = size - kSlimChecksumBytes;
  const std::uint32_t stored = getU32(data + body), computed = checksum(data, body);
  if (stored != computed) {
    char b[80];
    std::snprintf(b, sizeof b, "checksum mismatch (the file says CRC-32 %08x, its bytes give %08x)", stored, computed);
    throw VolumeError(name, b);
  }
  SlimModel m;
  m.degree = h.degree;
  m.tErr = h.tErr;
  m.alpha = h.alpha;
  m.root = h.root;
  try {
    m.surfels.reserve(std::size_t(h.count));
  } catch (const std::bad_alloc&) {  // within the budget, but the system has less
    throw VolumeError(name, "not enough memory for " + std::to_string(h.count) + " surfels");
  }
  const std::size_t record = slimRecordBytes(h.degree);
  for (std::uint64_t i = 0; i < h.count; ++i)
    m.surfels.push_back(decodeSurfel(data + kSlimHeaderBytes + std::size_t(i) * record, h.degree, h.version, i, name));
  const std::string problem = modelProblem(m);
  if (!problem.empty()) throw VolumeError(name, problem);
  return m;
}

SlimModel loadSlim(const std::string& path, std::uint64_t maxMemory) {
  const std::uint64_t size = requireRegularFile(path);
  // The header first: a lying count or a file beyond the budget is refused before the rest is read.
  const std::vector<std::uint8_t> head = readPrefix(path, kSlimHeaderBytes);
  if (head.size() != std::min<std::uint64_t>(size, kSlimHeaderBytes)) throw VolumeError(path, "truncated: the file shrank while it was read");
  (void)readHeader(head.data(), head.size(), size, path, maxMemory);
  std::vector<std::uint8_t> bytes;
  try {
    bytes.resize(std::size_t(size));
  } catch (const std::bad_alloc&) {
    throw VolumeError(path, "not enough memory to read its " + formatBytes(double(size)));
  }
  std::ifstream in(path, std::ios::binary);
  if (!in || !in.read(reinterpret_cast<char*>(bytes.data()), std::streamsize(size)))
    throw VolumeError(path, "truncated: the file shrank while it was read");
  return parseSlim(bytes.data(), bytes.size(), path, maxMemory);
}

SlimFileInfo inspectSlim(const std::string& path, std::uint64_t maxMemory) {
  const SlimModel m = loadSlim(path, maxMemory);
  SlimFileInfo info;
  std::uint8_t head[kVersionAt + 4] = {};
  std::ifstream in(path, std::ios::binary);
  in.read(reinterpret_cast<char*>(head), sizeof head);  // the reader checked it: 1 or 2
  info.version = getU32(head + kVersionAt);
  info.degree = m.degree;
  info.surfels = m.size();
  info.leaves = m.leafCount();
  info.tErr = m.tErr;
  info.alpha = m.alpha;
  info.root = m.root;
  // Levels never decrease along the array (a reader checked), so each change starts a new one.
  info.levels = 1;
  for (std::size_t i = 1; i < m.size(); ++i) info.levels += m.surfels[i].level != m.surfels[i - 1].level;
  return info;
}

bool isSlimInput(const std::string& path) {
  if (endsWithNoCase(path, ".slim")) return true;
  try {
    (void)requireRegularFile(path);
    const std::vector<std::uint8_t> head = readPrefix(path, sizeof kMagic);
    return head.size() == sizeof kMagic && std::memcmp(head.data(), kMagic, sizeof kMagic) == 0;
  } catch (const VolumeError&) {
    return false;
  }
}

}  // namespace isopoint
