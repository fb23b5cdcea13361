// The point-file parsers as functions of bytes in memory (no file is opened), and what they share:
// text lines and words, the memory-budget check, and the sink that gathers points and decides
// whether the normals survive. points.cpp opens files and dispatches to them.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

#include "core/point_cloud.h"
#include "volumes/points.h"

namespace isopoint {

/// The most bytes a PLY or OFF header may take; a longer one is refused (no end in sight).
constexpr std::size_t kMaxPointHeaderBytes = 64 * 1024;

/// PLY header from the first `headSize` bytes of a file of `fileSize` bytes; every element count up
/// to the vertex element is checked against the bytes after the header. Throws VolumeError.
[[nodiscard]] PointFileInfo inspectPly(const std::uint8_t* head, std::size_t headSize, std::uint64_t fileSize,
                                       const std::string& name);
/// A whole PLY file in memory: the vertex element and nothing after it is read.
[[nodiscard]] PointCloud parsePly(const std::uint8_t* data, std::size_t size, const std::string& name,
                                  const PointLoadOptions& options, PointFileInfo& info);
/// OFF header (keyword and counts) from the first bytes of a file of `fileSize` bytes.
[[nodiscard]] PointFileInfo inspectOff(const std::uint8_t* head, std::size_t headSize, std::uint64_t fileSize,
                                       const std::string& name);
/// A whole OFF file in memory: its vertices (faces are not read).
[[nodiscard]] PointCloud parseOff(const std::uint8_t* data, std::size_t size, const std::string& name,
                                  const PointLoadOptions& options, PointFileInfo& info);

/// Counts the data lines of XYZ text (lines neither blank nor `#` comments), fed in pieces so that
/// a file can be counted without holding it.
class XyzLineCounter {
 public:
  void feed(const std::uint8_t* data, std::size_t size);
  [[nodiscard]] std::uint64_t dataLines() const { return lines_; }

 private:
  enum class State { LineStart, Data, Skip };
  State state_ = State::LineStart;
  std::uint64_t lines_ = 0;
};
/// XYZ/PWN header: `dataLines` counted over the whole file, columns (normals or not) from its
/// first data line in `head` (the first bytes of the file; `whole` when they are all of it).
[[nodiscard]] PointFileInfo inspectXyz(const std::uint8_t* head, std::size_t headSize, bool whole,
                                       std::uint64_t dataLines, const std::string& format, const std::string& name);
/// Whole XYZ/PWN text in memory; `format` is "XYZ" or "PWN" (what the info says).
[[nodiscard]] PointCloud parseXyz(const std::uint8_t* data, std::size_t size, const std::string& format,
                                  const std::string& name, const PointLoadOptions& options, PointFileInfo& info);

/// The header of a `synthetic-points:` spec, checked, without generating the points.
[[nodiscard]] PointFileInfo inspectSyntheticPoints(const std::string& spec);

/// Throws VolumeError naming `name` unless `count` points at options.bytesPerPoint, plus
/// `heldBytes` the reader holds meanwhile, fit the memory budget.
void checkPointBudget(const std::string& name, std::uint64_t count, std::uint64_t heldBytes, const PointLoadOptions& options);

/// Gathers the points a parser reads. Normals are kept, normalised, until one is zero or not
/// finite: then the whole cloud's normals are dropped and a note says which point it was.
class PointSink {
 public:
  /// Room for `count` points (already checked against the file and the budget).
  PointSink(std::uint64_t count, bool normals, bool values);
  /// Appends a position; false when a coordinate is not finite as a float (nothing is appended).
  [[nodiscard]] bool addPosition(const glm::dvec3& p);
  /// Appends the normal of the last position, normalised; `where()` names that point ("vertex 17")
  /// in the note when this normal is the one that drops them all.
  template <class Where>
  void addNormal(const glm::dvec3& n, const Where& where) {
    if (!keepNormals_) return;
    if (const char* problem = appendUnitNormal(n)) dropNormals("normals dropped: " + where() + " has " + problem);
  }
  void addValue(double v) { cloud_.values.push_back(float(v)); }
  /// The cloud; sets info.normals to whether the normals survived and adds the drop note.
  [[nodiscard]] PointCloud finish(PointFileInfo& info);

 private:
  /// Appends n / |n|; the problem ("a zero normal") instead when it has no direction.
  [[nodiscard]] const char* appendUnitNormal(const glm::dvec3& n);
  void dropNormals(std::string note);
  PointCloud cloud_;
  bool keepNormals_;
  std::string dropNote_;
};

/// The lines of text in memory, numbered from `firstLine`, each without its '\n' (nor a '\r').
class TextLines {
 public:
  TextLines(const std::uint8_t* data, std::size_t size, std::uint64_t firstLine = 1)
      : data_(reinterpret_cast<const char*>(data)), size_(size), number_(firstLine - 1) {}
  /// The next line; false at the end of the text.
  bool next(std::string_view& line);
  /// The number of the line next() returned last.
  [[nodiscard]] std::uint64_t lineNumber() const { return number_; }
  /// Bytes of the text before the line next() returns next.
  [[nodiscard]] std::size_t offset() const { return pos_; }

 private:
  const char* data_;
  std::size_t size_, pos_ = 0;
  std::uint64_t number_;
};

/// The whitespace-separated words of a line, one at a time (nothing is allocated per word).
class Words {
 public:
  explicit Words(std::string_view line) : line_(line) {}
  /// The next word; false when none is left.
  bool next(std::string_view& word);
  /// How many words are left (consumes them).
  [[nodiscard]] std::size_t countRest();

 private:
  std::string_view line_;
  std::size_t pos_ = 0;
};

/// Space, tab, CR, VT, FF: what separates words in the text formats.
[[nodiscard]] inline bool isTextSpace(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\v' || c == '\f'; }
/// True when the line holds only whitespace.
[[nodiscard]] bool isBlank(std::string_view line);
/// A whole word as a number (C locale, a leading '+' allowed); false when it is not one or lies
/// outside the double range. NaN and infinities parse (callers refuse them where they matter).
[[nodiscard]] bool parseNumber(std::string_view word, double& value);
/// A whole word as a count: decimal digits only, below 2^64.
[[nodiscard]] bool parseCount(std::string_view word, std::uint64_t& value);
/// `text` in quotes for a message: at most 40 characters, anything unprintable as '?'.
[[nodiscard]] std::string quoted(std::string_view text);

}  // namespace isopoint
