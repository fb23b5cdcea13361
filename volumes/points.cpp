// Point inputs: which inputs are point scenes, opening only regular files (never blocking), the
// memory budget, and the dispatch to the format parsers.
#include "volumes/points.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <functional>

#include "volumes/input_file.h"
#include "volumes/load.h"
#include "volumes/point_formats.h"

namespace isopoint {

namespace {

const std::string kSyntheticPrefix = "synthetic-points:";

bool isSyntheticPoints(const std::string& input) { return input.rfind(kSyntheticPrefix, 0) == 0; }

bool endsWithNoCase(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() && std::equal(suffix.rbegin(), suffix.rend(), s.rbegin(), [](char a, char b) {
           return std::tolower(static_cast<unsigned char>(a)) == std::tolower(static_cast<unsigned char>(b));
         });
}

std::string formatByExtension(const std::string& path) {
  for (const char* ext : {"ply", "xyz", "pwn", "off"})
    if (endsWithNoCase(path, std::string(".") + ext)) return ext;
  return "";
}

std::string formatByMagic(const std::uint8_t* head, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(head), size);
  if (text.rfind("ply\n", 0) == 0 || text.rfind("ply\r\n", 0) == 0) return "ply";
  std::size_t end = 0;
  while (end < text.size() && end < 8 && !isTextSpace(text[end]) && text[end] != '\n') ++end;
  const std::string_view word = text.substr(0, end);
  const bool ended = end == text.size() || isTextSpace(text[end]) || text[end] == '\n';
  if (ended && (word == "OFF" || word == "COFF" || word == "NOFF" || word == "CNOFF")) return "off";
  return "";
}

std::string pointFormatOf(const std::string& path, const std::vector<std::uint8_t>& head) {
  std::string format = formatByExtension(path);
  if (format.empty()) format = formatByMagic(head.data(), head.size());
  if (format.empty()) throw VolumeError(path, "not a point file (expected .ply, .xyz, .pwn or .off, or a PLY or OFF header)");
  return format;
}

PointFileInfo inspectFile(const std::string& path, const RegularFile& file, const std::string& format) {
  const std::vector<std::uint8_t> head = file.readPrefix(kMaxPointHeaderBytes);
  if (format == "ply") return inspectPly(head.data(), head.size(), file.size(), path);
  if (format == "off") return inspectOff(head.data(), head.size(), file.size(), path);
  XyzLineCounter counter;
  file.forEachChunk(1 << 20, [&counter](const std::uint8_t* data, std::size_t size) { counter.feed(data, size); });
  return inspectXyz(head.data(), head.size(), head.size() == file.size(), counter.dataLines(), format == "pwn" ? "PWN" : "XYZ", path);
}

/// Runs `read`, making every failure a VolumeError that starts with `input`.
template <class Read>
auto namingInput(const std::string& input, const Read& read) -> decltype(read()) {
  try {
    return read();
  } catch (const VolumeError& e) {
    if (std::string(e.what()).rfind(input, 0) == 0) throw;
    throw VolumeError(input, e.what());
  } catch (const std::bad_alloc&) {
    throw VolumeError(input, "not enough memory to read its points");
  } catch (const std::exception& e) {
    throw VolumeError(input, e.what());
  }
}

}  // namespace

namespace {

/// Why `count` points and `heldBytes` do not fit the budget ("needs ..."); empty when they do.
std::string budgetShortfall(std::uint64_t count, std::uint64_t heldBytes, const PointLoadOptions& options) {
  const std::uint64_t budget = options.maxMemory ? options.maxMemory : defaultMemoryBudget();
  const double need = double(count) * options.bytesPerPoint + double(heldBytes);
  if (need <= double(budget)) return "";
  char perPoint[32];
  std::snprintf(perPoint, sizeof perPoint, "%g", options.bytesPerPoint);
  const std::string points = std::to_string(count) + " points at " + perPoint + " bytes each";
  const std::string file = "the " + formatBytes(double(heldBytes)) + " file held while reading";
  const std::string what = !heldBytes ? points : !count ? file : points + ", plus " + file;
  return "needs " + formatBytes(need) + " (" + what + "), more than the memory budget of " + formatBytes(double(budget)) +
         " (--max-memory)";
}

}  // namespace

void checkPointBudget(const std::string& name, std::uint64_t count, std::uint64_t heldBytes, const PointLoadOptions& options) {
  if (!(options.bytesPerPoint >= 0 && std::isfinite(options.bytesPerPoint)))
    throw VolumeError(name, "bytes per point must be a finite number >= 0");
  const std::string shortfall = budgetShortfall(count, heldBytes, options);
  if (!shortfall.empty()) throw VolumeError(name, shortfall);
}

PointSink::PointSink(std::uint64_t count, bool normals, bool values) : keepNormals_(normals) {
  cloud_.positions.reserve(std::size_t(count));
  if (normals) cloud_.normals.reserve(std::size_t(count));
  if (values) cloud_.values.reserve(std::size_t(count));
}

bool PointSink::addPosition(const glm::dvec3& p) {
  const glm::vec3 f(p);
  if (!(std::isfinite(f.x) && std::isfinite(f.y) && std::isfinite(f.z))) return false;
  cloud_.positions.push_back(f);
  return true;
}

const char* PointSink::appendUnitNormal(const glm::dvec3& n) {
  if (!(std::isfinite(n.x) && std::isfinite(n.y) && std::isfinite(n.z))) return "a non-finite normal";
  // Scaled by the largest component first, so that neither tiny nor huge components under- or overflow.
  const double largest = std::max(std::abs(n.x), std::max(std::abs(n.y), std::abs(n.z)));
  if (largest == 0) return "a zero normal";
  const glm::dvec3 scaled = n / largest;
  cloud_.normals.push_back(glm::vec3(scaled / glm::length(scaled)));
  return nullptr;
}

void PointSink::dropNormals(std::string note) {
  keepNormals_ = false;
  cloud_.normals.clear();
  cloud_.normals.shrink_to_fit();
  dropNote_ = std::move(note);
}

PointCloud PointSink::finish(PointFileInfo& info) {
  info.normals = keepNormals_;
  if (!dropNote_.empty()) info.notes.push_back(dropNote_);
  return std::move(cloud_);
}

bool isPointInput(const std::string& input) {
  if (isSyntheticPoints(input)) return true;
  if (!formatByExtension(input).empty()) return true;
  try {
    const RegularFile file(input);
    const std::vector<std::uint8_t> head = file.readPrefix(8);
    return !formatByMagic(head.data(), head.size()).empty();
  } catch (const VolumeError&) {
    return false;
  }
}

PointFileInfo inspectPoints(const std::string& input, const PointLoadOptions& options) {
  return namingInput(input, [&] {
    if (isSyntheticPoints(input)) return inspectSyntheticPoints(input);
    const RegularFile file(input);
    PointFileInfo info = inspectFile(input, file, pointFormatOf(input, file.readPrefix(8)));
    const std::string shortfall = budgetShortfall(info.count, file.size(), options);
    if (!shortfall.empty()) info.notes.push_back("loading it " + shortfall);
    return info;
  });
}

PointCloud loadPoints(const std::string& input, const PointLoadOptions& options, PointFileInfo* info) {
  PointFileInfo local;
  PointFileInfo& out = info ? *info : local;
  PointCloud cloud = namingInput(input, [&] {
    if (isSyntheticPoints(input)) {
      out = inspectSyntheticPoints(input);
      checkPointBudget(input, out.count, 0, options);
      return makeSyntheticPoints(input);
    }
    const RegularFile file(input);
    const std::string format = pointFormatOf(input, file.readPrefix(8));
    // The header's count (XYZ has none: its lines are counted once the file is in memory) and the
    // file itself must fit the budget before the file is read.
    const std::uint64_t count = format == "xyz" || format == "pwn" ? 0 : inspectFile(input, file, format).count;
    checkPointBudget(input, count, file.size(), options);
    const std::vector<std::uint8_t> bytes = file.readAll();
    return parsePoints(format, bytes.data(), bytes.size(), input, options, &out);
  });
  namingInput(input, [&] { validatePointCloud(cloud); });
  return cloud;
}

PointCloud parsePoints(const std::string& format, const std::uint8_t* data, std::size_t size, const std::string& name,
                       const PointLoadOptions& options, PointFileInfo* info) {
  PointFileInfo local;
  PointFileInfo& out = info ? *info : local;
  out = PointFileInfo{};
  static const std::uint8_t kNothing = 0;
  if (data == nullptr) {  // no bytes: the parsers still get a valid pointer
    data = &kNothing;
    size = 0;
  }
  PointCloud cloud = namingInput(name, [&] {
    if (format == "ply") return parsePly(data, size, name, options, out);
    if (format == "xyz" || format == "pwn") return parseXyz(data, size, format == "pwn" ? "PWN" : "XYZ", name, options, out);
    if (format == "off") return parseOff(data, size, name, options, out);
    throw VolumeError(name, "unknown point format '" + format + "' (expected ply, xyz, pwn or off)");
  });
  if (cloud.size() == 0) throw VolumeError(name, "holds no points");
  return cloud;
}

}  // namespace isopoint
