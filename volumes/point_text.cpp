// The text point formats: XYZ / PWN (`x y z` or `x y z nx ny nz` per line) and OFF (Geomview's
// object file format: its vertices; faces are not read), and the line and word reading that the
// PLY ASCII reader shares.
#include <charconv>
#include <cstring>

#include "volumes/load.h"
#include "volumes/point_formats.h"

namespace isopoint {

bool TextLines::next(std::string_view& line) {
  if (pos_ >= size_) return false;
  const char* start = data_ + pos_;
  const void* newline = std::memchr(start, '\n', size_ - pos_);
  std::size_t length = newline ? std::size_t(static_cast<const char*>(newline) - start) : size_ - pos_;
  pos_ += length + (newline ? 1 : 0);
  ++number_;
  if (length > 0 && start[length - 1] == '\r') --length;
  line = std::string_view(start, length);
  return true;
}

bool Words::next(std::string_view& word) {
  while (pos_ < line_.size() && isTextSpace(line_[pos_])) ++pos_;
  if (pos_ >= line_.size()) return false;
  const std::size_t start = pos_;
  while (pos_ < line_.size() && !isTextSpace(line_[pos_])) ++pos_;
  word = line_.substr(start, pos_ - start);
  return true;
}

std::size_t Words::countRest() {
  std::size_t n = 0;
  for (std::string_view word; next(word);) ++n;
  return n;
}

bool isBlank(std::string_view line) {
  for (char c : line)
    if (!isTextSpace(c)) return false;
  return true;
}

bool parseNumber(std::string_view word, double& value) {
  // from_chars is locale-independent but takes no '+' sign, which text writers may emit.
  if (!word.empty() && word.front() == '+') {
    word.remove_prefix(1);
    if (!word.empty() && word.front() == '-') return false;
  }
  if (word.empty()) return false;
  const auto [end, error] = std::from_chars(word.data(), word.data() + word.size(), value);
  return error == std::errc() && end == word.data() + word.size();
}

bool parseCount(std::string_view word, std::uint64_t& value) {
  if (word.empty()) return false;
  for (char c : word)
    if (c < '0' || c > '9') return false;
  const auto [end, error] = std::from_chars(word.data(), word.data() + word.size(), value);
  return error == std::errc() && end == word.data() + word.size();
}

std::string quoted(std::string_view text) {
  constexpr std::size_t kShown = 40;
  std::string out = "'";
  for (std::size_t i = 0; i < text.size() && i < kShown; ++i) {
    const unsigned char c = static_cast<unsigned char>(text[i]);
    out += c >= 0x20 && c < 0x7f ? char(c) : '?';
  }
  return out + (text.size() > kShown ? "...'" : "'");
}

// --- XYZ / PWN -----------------------------------------------------------------------------------

void XyzLineCounter::feed(const std::uint8_t* data, std::size_t size) {
  const char* text = reinterpret_cast<const char*>(data);
  for (std::size_t i = 0; i < size; ++i) {
    if (state_ != State::LineStart) {  // the rest of this line does not matter: jump to its end
      const void* newline = std::memchr(text + i, '\n', size - i);
      if (!newline) return;
      i = std::size_t(static_cast<const char*>(newline) - text);
      state_ = State::LineStart;
      continue;
    }
    const char c = text[i];
    if (c == '\n' || isTextSpace(c)) continue;
    state_ = c == '#' ? State::Skip : State::Data;
    if (state_ == State::Data) ++lines_;
  }
}

namespace {

/// A line that holds a point: neither blank nor a `#` comment (as XyzLineCounter counts them).
bool isXyzDataLine(std::string_view line) {
  for (char c : line)
    if (!isTextSpace(c)) return c != '#';
  return false;
}

const char* kXyzColumns = "3: x y z, or 6: x y z nx ny nz";

}  // namespace

PointFileInfo inspectXyz(const std::uint8_t* head, std::size_t headSize, bool whole, std::uint64_t dataLines,
                         const std::string& format, const std::string& name) {
  PointFileInfo info;
  info.format = format;
  info.count = dataLines;
  TextLines lines(head, headSize);
  for (std::string_view line; lines.next(line);) {
    if (!isXyzDataLine(line)) continue;
    const bool complete = whole || head[lines.offset() - 1] == '\n';
    if (!complete) break;
    const std::size_t columns = Words(line).countRest();
    if (columns != 3 && columns != 6)
      throw VolumeError(name, "line " + std::to_string(lines.lineNumber()) + " has " + std::to_string(columns) +
                                  " columns (expected " + kXyzColumns + ")");
    info.normals = columns == 6;
    info.properties = {"x", "y", "z"};
    if (info.normals) info.properties.insert(info.properties.end(), {"nx", "ny", "nz"});
    return info;
  }
  if (dataLines > 0)
    info.notes.push_back("the first point lies past the first " + std::to_string(headSize) +
                         " bytes: whether the points have normals is known only once they are read");
  return info;
}

PointCloud parseXyz(const std::uint8_t* data, std::size_t size, const std::string& format, const std::string& name,
                    const PointLoadOptions& options, PointFileInfo& info) {
  XyzLineCounter counter;
  counter.feed(data, size);
  checkPointBudget(name, counter.dataLines(), size, options);
  info = inspectXyz(data, size, true, counter.dataLines(), format, name);
  const std::size_t columns = info.normals ? 6 : 3;
  PointSink sink(counter.dataLines(), info.normals, false);
  TextLines lines(data, size);
  std::uint64_t point = 0, firstLine = 0;
  for (std::string_view line; lines.next(line);) {
    if (!isXyzDataLine(line)) continue;
    const auto where = [&] { return "line " + std::to_string(lines.lineNumber()); };
    if (firstLine == 0) firstLine = lines.lineNumber();
    Words words(line);
    double v[6];
    std::size_t found = 0;
    for (std::string_view word; found < columns && words.next(word); ++found)
      if (!parseNumber(word, v[found])) throw VolumeError(name, where() + ": " + quoted(word) + " is not a number");
    found += words.countRest();
    if (found != columns)
      throw VolumeError(name, where() + " has " + std::to_string(found) + " columns, the first point's line " +
                                  std::to_string(firstLine) + " has " + std::to_string(columns) +
                                  " (every line needs the same: " + kXyzColumns + ")");
    if (!sink.addPosition({v[0], v[1], v[2]}))
      throw VolumeError(name, where() + ": point " + std::to_string(point) + " has a non-finite coordinate");
    if (columns == 6) sink.addNormal({v[3], v[4], v[5]}, [&] { return "point " + std::to_string(point) + " (" + where() + ")"; });
    ++point;
  }
  return sink.finish(info);
}

// --- OFF -----------------------------------------------------------------------------------------

namespace {

/// What an OFF header says and where its vertices begin.
struct OffHeader {
  PointFileInfo info;
  bool normals = false, colours = false;
  std::size_t bodyOffset = 0;       ///< bytes before the first vertex line
  std::uint64_t headerLines = 0;    ///< lines before it
};

/// The line without its `#` comment.
std::string_view uncommented(std::string_view line) { return line.substr(0, line.find('#')); }

std::uint64_t offCount(std::string_view word, const char* what, const std::string& name) {
  std::uint64_t n = 0;
  if (!parseCount(word, n))
    throw VolumeError(name, std::string("the ") + what + " count " + quoted(word) + " is not a whole number below 2^64");
  return n;
}

OffHeader readOffHeader(const std::uint8_t* head, std::size_t headSize, std::uint64_t fileSize, const std::string& name) {
  const std::size_t limit = std::min(headSize, kMaxPointHeaderBytes);
  TextLines lines(head, limit);
  OffHeader h;
  std::string_view line, word;
  const bool partial = limit < fileSize;  // only the first bytes of a longer file are here
  const auto tooLong = [&] {
    return VolumeError(name, "OFF header longer than " + std::to_string(kMaxPointHeaderBytes) + " bytes (no vertex count in sight)");
  };
  // The next line with words; false at the end of the text.
  const auto nextContentLine = [&] {
    while (lines.next(line)) {
      if (partial && lines.offset() == limit && head[limit - 1] != '\n') throw tooLong();  // a line cut by the limit
      line = uncommented(line);
      if (!isBlank(line)) return true;
    }
    if (partial) throw tooLong();
    return false;
  };
  if (!nextContentLine()) throw VolumeError(name, "not an OFF file (no OFF keyword)");
  Words words(line);
  (void)words.next(word);
  const std::string keyword(word);
  if (keyword != "OFF" && keyword != "COFF" && keyword != "NOFF" && keyword != "CNOFF") {
    if (keyword.size() > 3 && keyword.compare(keyword.size() - 3, 3, "OFF") == 0)
      throw VolumeError(name, "unsupported OFF variant " + quoted(keyword) + " (isopoint reads OFF, COFF, NOFF and CNOFF)");
    throw VolumeError(name, "not an OFF file (its first word is " + quoted(keyword) + ", not OFF)");
  }
  h.colours = keyword.find('C') != std::string::npos;
  h.normals = keyword.find('N') != std::string::npos;
  std::string_view counts[3];
  std::size_t found = 0;
  for (; found < 3 && words.next(word); ++found) counts[found] = word;
  if (found > 0 && counts[0] == "BINARY") throw VolumeError(name, "binary OFF is not supported (only text)");
  if (found == 0) {  // the counts follow on a line of their own
    if (!nextContentLine()) throw VolumeError(name, "truncated OFF header: no vertex count");
    words = Words(line);
    for (; found < 3 && words.next(word); ++found) counts[found] = word;
  }
  if (found != 3 || words.countRest() != 0)
    throw VolumeError(name, "line " + std::to_string(lines.lineNumber()) + ": expected the counts 'vertices faces edges'");
  const std::uint64_t vertices = offCount(counts[0], "vertex", name), faces = offCount(counts[1], "face", name);
  (void)offCount(counts[2], "edge", name);
  h.bodyOffset = lines.offset();
  h.headerLines = lines.lineNumber();
  // Each vertex line holds at least its words, each of one character and a separator.
  const std::uint64_t wordsPerVertex = 3 + (h.normals ? 3 : 0) + (h.colours ? 1 : 0), left = fileSize - h.bodyOffset;
  std::uint64_t least = 0;
  const bool overflow = __builtin_mul_overflow(vertices, 2 * wordsPerVertex, &least);
  if (overflow || least > left + 1)
    throw VolumeError(name, "truncated or a lying count: " + std::to_string(vertices) + " vertices need at least " +
                                (overflow ? std::string("2^64") : std::to_string(least)) + " bytes, the file has " +
                                std::to_string(left) + " after its header");
  h.info.format = keyword;
  h.info.count = vertices;
  h.info.properties = {"x", "y", "z"};
  if (h.normals) h.info.properties.insert(h.info.properties.end(), {"nx", "ny", "nz"});
  if (h.colours) h.info.properties.push_back("colour (skipped)");
  h.info.normals = h.normals;
  h.info.notes.push_back(std::to_string(faces) + (faces == 1 ? " face" : " faces") + " skipped");
  return h;
}

}  // namespace

PointFileInfo inspectOff(const std::uint8_t* head, std::size_t headSize, std::uint64_t fileSize, const std::string& name) {
  return readOffHeader(head, headSize, fileSize, name).info;
}

PointCloud parseOff(const std::uint8_t* data, std::size_t size, const std::string& name, const PointLoadOptions& options,
                    PointFileInfo& info) {
  const OffHeader h = readOffHeader(data, size, size, name);
  checkPointBudget(name, h.info.count, size, options);
  info = h.info;
  const std::size_t fixed = 3 + (h.normals ? 3 : 0);
  const std::string layout = std::string(h.normals ? "x y z nx ny nz" : "x y z") + (h.colours ? " and 1 to 4 colour values" : "");
  PointSink sink(h.info.count, h.normals, false);
  TextLines lines(data + h.bodyOffset, size - h.bodyOffset, h.headerLines + 1);
  for (std::uint64_t vertex = 0; vertex < h.info.count; ++vertex) {
    std::string_view line;
    do {
      if (!lines.next(line))
        throw VolumeError(name, "truncated: the file ends after " + std::to_string(vertex) + " of " +
                                    std::to_string(h.info.count) + " vertices");
      line = uncommented(line);
    } while (isBlank(line));
    const auto where = [&] { return "line " + std::to_string(lines.lineNumber()); };
    Words words(line);
    double v[6];
    std::size_t found = 0;
    for (std::string_view word; found < fixed && words.next(word); ++found)
      if (!parseNumber(word, v[found])) throw VolumeError(name, where() + ": " + quoted(word) + " is not a number");
    const std::size_t extra = words.countRest();
    if (found < fixed || (h.colours ? extra < 1 || extra > 4 : extra != 0))
      throw VolumeError(name, where() + ": vertex " + std::to_string(vertex) + " has " + std::to_string(found + extra) +
                                  " values, a " + h.info.format + " vertex has " + layout);
    if (!sink.addPosition({v[0], v[1], v[2]}))
      throw VolumeError(name, where() + ": vertex " + std::to_string(vertex) + " has a non-finite coordinate");
    if (h.normals) sink.addNormal({v[3], v[4], v[5]}, [&] { return "vertex " + std::to_string(vertex) + " (" + where() + ")"; });
  }
  return sink.finish(info);
}

}  // namespace isopoint
