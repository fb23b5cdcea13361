// The patch readers: BPT, Newell's indexed format, the RIB subset and `synthetic-patches:`, each
// checking counts against the bytes present and the memory budget before allocating, then the
// shared finish (validation, orientation, info).
#include "volumes/patch_files.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <stdexcept>
#include <utility>

#include "volumes/input_file.h"
#include "volumes/load.h"
#include "volumes/point_formats.h"
#include "volumes/synthetic_spec.h"

namespace isopoint {

namespace {

const std::string kSyntheticPrefix = "synthetic-patches:";
constexpr int kMaxSplit = 64;
/// Bytes read to tell a Newell file (no extension) from anything else.
constexpr std::size_t kSniffBytes = 4096;
/// The largest extent of a set read: squared lengths must stay far inside the double range.
constexpr double kMaxPatchExtent = 1e100;

bool isSyntheticPatches(const std::string& input) { return input.rfind(kSyntheticPrefix, 0) == 0; }

bool endsWithNoCase(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() && std::equal(suffix.rbegin(), suffix.rend(), s.rbegin(), [](char a, char b) {
           return std::tolower(static_cast<unsigned char>(a)) == std::tolower(static_cast<unsigned char>(b));
         });
}

std::string formatByExtension(const std::string& path) {
  if (endsWithNoCase(path, ".bpt")) return "bpt";
  if (endsWithNoCase(path, ".rib")) return "rib";
  return "";
}

/// "line 12", for messages.
std::string atLine(std::uint64_t line) { return "line " + std::to_string(line); }

std::string plural(std::uint64_t n, const char* one, const char* many) { return std::to_string(n) + " " + (n == 1 ? one : many); }

// --- memory -------------------------------------------------------------------------------------

/// Bytes one patch of degree du x dv takes in a PatchSet.
double patchBytes(int du, int dv) { return double(sizeof(BezierPatch)) + double((du + 1) * (dv + 1)) * sizeof(glm::dvec3); }

/// The memory budget of one read: the bytes the reader holds (the file) plus what it builds.
class PatchBudget {
 public:
  PatchBudget(std::string name, std::uint64_t maxMemory, std::uint64_t heldBytes)
      : name_(std::move(name)), budget_(double(maxMemory ? maxMemory : defaultMemoryBudget())), held_(double(heldBytes)) {
    if (held_ > budget_)
      throw VolumeError(name_, "the " + formatBytes(held_) + " file is more than the memory budget of " + formatBytes(budget_) +
                                   " (--max-memory)");
  }
  /// Throws unless `bytes` more would fit, without counting them: the check before a count read
  /// from the file is trusted. `what` says what they are ("1000 patches at 128 bytes or more each").
  void check(double bytes, const std::string& what) const {
    if (held_ + used_ + bytes > budget_) throw shortfall(bytes, what);
  }
  /// Counts `bytes` more; throws when they pass the budget.
  void take(double bytes, const std::string& what) {
    check(bytes, what);
    used_ += bytes;
  }

 private:
  [[nodiscard]] VolumeError shortfall(double bytes, const std::string& what) const {
    return VolumeError(name_, "needs at least " + formatBytes(held_ + used_ + bytes) + " (" + what + ", besides the " +
                                  formatBytes(held_ + used_) + " held while reading), more than the memory budget of " +
                                  formatBytes(budget_) + " (--max-memory)");
  }
  std::string name_;
  double budget_, held_, used_ = 0;
};

/// Throws unless `count` items of at least `least` bytes of text each fit in the `left` bytes
/// there are (plus one: the last item may lack its separator). Runs before a count is trusted.
void requireText(const std::string& name, std::uint64_t count, std::uint64_t least, std::uint64_t left,
                 const std::string& items, const std::string& after) {
  std::uint64_t need = 0;
  const bool overflow = __builtin_mul_overflow(count, least, &need);
  if (overflow || need > left + 1)
    throw VolumeError(name, "truncated or a lying count: " + std::to_string(count) + " " + items + " need at least " +
                                (overflow ? std::string("2^64") : std::to_string(need)) + " bytes, the file has " +
                                std::to_string(left) + " " + after);
}

// --- text ---------------------------------------------------------------------------------------

/// The whitespace-separated words of a text across its lines, with the number of each one's line.
class TextWords {
 public:
  TextWords(const std::uint8_t* data, std::size_t size) : begin_(reinterpret_cast<const char*>(data)), size_(size), lines_(data, size) {}
  /// The next word; false at the end of the text.
  bool next(std::string_view& word) {
    for (std::string_view line; !words_.next(word);) {
      if (!lines_.next(line)) return false;
      words_ = Words(line);
    }
    return true;
  }
  /// The line of the word next() returned last.
  [[nodiscard]] std::uint64_t line() const { return lines_.lineNumber(); }
  /// Bytes of the text after `word` (one next() returned).
  [[nodiscard]] std::uint64_t bytesAfter(std::string_view word) const {
    return size_ - std::size_t(word.data() + word.size() - begin_);
  }

 private:
  const char* begin_;
  std::size_t size_;
  TextLines lines_;
  Words words_{std::string_view()};
};

std::string_view trimmed(std::string_view s) {
  while (!s.empty() && isTextSpace(s.front())) s.remove_prefix(1);
  while (!s.empty() && isTextSpace(s.back())) s.remove_suffix(1);
  return s;
}

/// The comma-separated fields of a line, trimmed, into `fields` (at most `most` of them); returns
/// how many the line has, those past `most` included.
std::size_t splitCommas(std::string_view line, std::string_view* fields, std::size_t most) {
  std::size_t n = 0;
  for (std::size_t start = 0;; ++n) {
    const std::size_t comma = line.find(',', start);
    if (n < most) fields[n] = trimmed(line.substr(start, comma == std::string_view::npos ? comma : comma - start));
    if (comma == std::string_view::npos) return n + 1;
    start = comma + 1;
  }
}

bool isFinite(const glm::dvec3& p) { return std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z); }

// --- BPT ----------------------------------------------------------------------------------------

/// The least text a BPT patch takes: "1 1\n" and 12 one-digit numbers, each with a separator.
constexpr std::uint64_t kLeastBptPatchBytes = 4 + 12 * 2;

BezierPatch readBptPatch(TextWords& words, std::uint64_t patch, std::uint64_t count, const std::string& name, PatchBudget& budget) {
  // The messages are made only when needed: a file holds millions of numbers.
  const auto which = [&] { return "patch " + std::to_string(patch + 1); };
  const auto truncated = [&](const std::string& what) {
    return VolumeError(name, "truncated: the file ends in " + which() + " of " + std::to_string(count) + " (expected " + what + ")");
  };
  std::string_view word;
  int degree[2];
  for (int axis = 0; axis < 2; ++axis) {
    const std::string uv = axis == 0 ? "u" : "v";
    if (!words.next(word)) throw truncated("its " + uv + " degree");
    std::uint64_t d = 0;
    if (!parseCount(word, d) || d < 1 || d > std::uint64_t(kMaxPatchDegree))
      throw VolumeError(name, atLine(words.line()) + ": " + which() + " has " + uv + " degree " + quoted(word) + " (1.." +
                                  std::to_string(kMaxPatchDegree) + " allowed)");
    degree[axis] = int(d);
  }
  budget.take(patchBytes(degree[0], degree[1]), which());
  BezierPatch p;
  p.degreeU = degree[0];
  p.degreeV = degree[1];
  p.control.resize(std::size_t(degree[0] + 1) * std::size_t(degree[1] + 1));
  const auto point = [&](std::size_t k) { return "control point " + std::to_string(k + 1) + " of " + std::to_string(p.control.size()); };
  // BPT lists the points row by row in u, as control[i * (degreeV + 1) + j] holds them.
  for (std::size_t k = 0; k < p.control.size(); ++k) {
    for (int c = 0; c < 3; ++c) {
      if (!words.next(word)) throw truncated(std::string("the ") + "xyz"[c] + " of " + point(k));
      if (!parseNumber(word, p.control[k][c]))
        throw VolumeError(name, atLine(words.line()) + ": " + which() + ", " + point(k) + ": " + quoted(word) + " is not a number");
    }
    if (!isFinite(p.control[k]))
      throw VolumeError(name, atLine(words.line()) + ": " + which() + " has a control point that is not finite (" +
                                  std::to_string(k + 1) + " of " + std::to_string(p.control.size()) + ")");
  }
  return p;
}

PatchSet parseBpt(const std::uint8_t* data, std::size_t size, const std::string& name, PatchBudget& budget) {
  TextWords words(data, size);
  std::string_view word;
  if (!words.next(word)) throw VolumeError(name, "empty: no patch count");
  std::uint64_t count = 0;
  if (!parseCount(word, count))
    throw VolumeError(name, atLine(words.line()) + ": the patch count " + quoted(word) + " is not a whole number below 2^64");
  if (count == 0) throw VolumeError(name, "holds no patches (its patch count is 0)");
  requireText(name, count, kLeastBptPatchBytes, words.bytesAfter(word), "patches", "after the count");
  budget.check(double(count) * patchBytes(1, 1), std::to_string(count) + " patches at " +
                                                     std::to_string(std::uint64_t(patchBytes(1, 1))) + " bytes or more each");
  PatchSet set;
  set.patches.reserve(std::size_t(count));
  for (std::uint64_t p = 0; p < count; ++p) set.patches.push_back(readBptPatch(words, p, count, name, budget));
  if (words.next(word))
    throw VolumeError(name, atLine(words.line()) + ": " + quoted(word) + " follows the last of the " + plural(count, "patch", "patches") +
                                " (trailing data)");
  return set;
}

// --- Newell -------------------------------------------------------------------------------------

/// The least text of a Newell patch line ("1,1,...,1\n": 16 digits, 15 commas) and vertex line.
constexpr std::uint64_t kLeastNewellPatchBytes = 32, kLeastNewellVertexBytes = 6;

/// One patch line of a Newell file: its 16 one-based indices and where it was.
struct NewellPatch {
  std::array<std::uint64_t, 16> index;
  std::uint64_t line;
};

/// The lines of a text that are not blank.
class ContentLines {
 public:
  ContentLines(const std::uint8_t* data, std::size_t size) : lines_(data, size) {}
  bool next(std::string_view& line) {
    while (lines_.next(line))
      if (!isBlank(line)) return true;
    return false;
  }
  [[nodiscard]] std::uint64_t line() const { return lines_.lineNumber(); }
  [[nodiscard]] std::uint64_t bytesLeft(std::size_t size) const { return size - lines_.offset(); }

 private:
  TextLines lines_;
};

std::uint64_t newellCount(std::string_view line, std::uint64_t number, const char* what, const std::string& name) {
  std::uint64_t n = 0;
  if (!parseCount(trimmed(line), n))
    throw VolumeError(name, atLine(number) + ": the " + what + " count " + quoted(trimmed(line)) + " is not a whole number below 2^64");
  return n;
}

std::vector<NewellPatch> readNewellIndices(ContentLines& text, std::uint64_t count, const std::string& name) {
  std::vector<NewellPatch> patches(static_cast<std::size_t>(count));
  for (std::uint64_t p = 0; p < count; ++p) {
    std::string_view line;
    if (!text.next(line))
      throw VolumeError(name, "truncated: the file ends after " + std::to_string(p) + " of " + std::to_string(count) +
                                  " patch index lines");
    const auto which = [&] { return atLine(text.line()) + ": patch " + std::to_string(p + 1); };
    std::string_view fields[16];
    const std::size_t found = splitCommas(line, fields, 16);
    if (found != 16)
      throw VolumeError(name, which() + " has " + std::to_string(found) + " comma-separated indices, not 16 (the format holds bicubic patches only)");
    for (int k = 0; k < 16; ++k)
      if (!parseCount(fields[k], patches[p].index[k]))
        throw VolumeError(name, which() + ": index " + std::to_string(k + 1) + " " + quoted(fields[k]) + " is not a whole number");
    patches[p].line = text.line();
  }
  return patches;
}

/// The vertices and the line each stands on.
struct NewellVertices {
  std::vector<glm::dvec3> points;
  std::vector<std::uint64_t> lines;
};

NewellVertices readNewellVertices(ContentLines& text, std::uint64_t count, const std::string& name) {
  NewellVertices v;
  v.points.resize(std::size_t(count));
  v.lines.resize(std::size_t(count));
  for (std::uint64_t k = 0; k < count; ++k) {
    std::string_view line;
    if (!text.next(line))
      throw VolumeError(name, "truncated: the file ends after " + std::to_string(k) + " of " + std::to_string(count) + " vertices");
    const auto which = [&] { return atLine(text.line()) + ": vertex " + std::to_string(k + 1); };
    std::string_view fields[3];
    const std::size_t found = splitCommas(line, fields, 3);
    if (found != 3) throw VolumeError(name, which() + " has " + std::to_string(found) + " comma-separated values, not x,y,z");
    for (int c = 0; c < 3; ++c)
      if (!parseNumber(fields[c], v.points[k][c])) throw VolumeError(name, which() + ": " + quoted(fields[c]) + " is not a number");
    v.lines[k] = text.line();
  }
  return v;
}

PatchSet parseNewell(const std::uint8_t* data, std::size_t size, const std::string& name, PatchBudget& budget, PatchFileInfo& info) {
  ContentLines text(data, size);
  std::string_view line;
  if (!text.next(line)) throw VolumeError(name, "empty: no patch count");
  const std::uint64_t count = newellCount(line, text.line(), "patch", name);
  if (count == 0) throw VolumeError(name, "holds no patches (its patch count is 0)");
  requireText(name, count, kLeastNewellPatchBytes, text.bytesLeft(size), "patches", "after the patch count");
  budget.take(double(count) * double(sizeof(NewellPatch)), "the index lines of " + plural(count, "patch", "patches"));
  budget.check(double(count) * patchBytes(3, 3), plural(count, "patch", "patches"));
  const std::vector<NewellPatch> patches = readNewellIndices(text, count, name);

  if (!text.next(line)) throw VolumeError(name, "truncated: no vertex count after the " + plural(count, "patch", "patches"));
  const std::uint64_t vertexCount = newellCount(line, text.line(), "vertex", name);
  requireText(name, vertexCount, kLeastNewellVertexBytes, text.bytesLeft(size), "vertices", "after the vertex count");
  budget.take(double(vertexCount) * (sizeof(glm::dvec3) + sizeof(std::uint64_t)), plural(vertexCount, "vertex", "vertices"));
  const NewellVertices vertices = readNewellVertices(text, vertexCount, name);
  if (text.next(line))
    throw VolumeError(name, atLine(text.line()) + ": " + quoted(line) + " follows the last of the " +
                                plural(vertexCount, "vertex", "vertices") + " (trailing data)");

  PatchSet set;
  set.patches.reserve(patches.size());
  std::vector<bool> used(vertices.points.size(), false);
  for (std::size_t p = 0; p < patches.size(); ++p) {
    const auto which = [&] { return atLine(patches[p].line) + ": patch " + std::to_string(p + 1); };
    budget.take(patchBytes(3, 3), "patch " + std::to_string(p + 1));
    BezierPatch patch;
    patch.control.reserve(16);
    for (int k = 0; k < 16; ++k) {
      const std::uint64_t index = patches[p].index[k];
      if (index == 0 || index > vertexCount)
        throw VolumeError(name, which() + ": index " + std::to_string(k + 1) + " is " + std::to_string(index) + ", outside 1.." +
                                    std::to_string(vertexCount) + " (the indices count the vertices from 1)");
      if (!isFinite(vertices.points[index - 1]))
        throw VolumeError(name, which() + " has a control point that is not finite (vertex " + std::to_string(index) + ", " +
                                    atLine(vertices.lines[index - 1]) + ")");
      used[index - 1] = true;
      patch.control.push_back(vertices.points[index - 1]);
    }
    set.patches.push_back(std::move(patch));
  }
  const auto unused = std::uint64_t(std::count(used.begin(), used.end(), false));
  if (unused > 0) info.notes.push_back(plural(unused, "vertex", "vertices") + " unreferenced");
  return set;
}

bool looksLikeNewell(const std::uint8_t* head, std::size_t size) {
  TextLines text(head, size);
  std::string_view line;
  std::uint64_t n = 0;
  if (!text.next(line) || !parseCount(trimmed(line), n)) return false;
  while (text.next(line)) {
    if (isBlank(line)) continue;
    std::string_view fields[16];
    if (splitCommas(line, fields, 16) != 16) return false;
    for (std::string_view field : fields)
      if (!parseCount(field, n)) return false;
    return true;
  }
  return false;
}

// --- RIB: tokens --------------------------------------------------------------------------------

struct RibToken {
  enum class Kind { End, Request, String, Number, Open, Close };
  Kind kind = Kind::End;
  std::string_view text;  ///< the request's name, the string without its quotes, or the number as written
  double number = 0;
  std::uint64_t line = 0;
};

/// RIB's ASCII encoding: requests (identifiers), "strings", numbers, [ and ], `#` comments.
class RibLexer {
 public:
  RibLexer(const std::uint8_t* data, std::size_t size, const std::string& name)
      : text_(reinterpret_cast<const char*>(data)), size_(size), name_(name) {}
  const RibToken& peek() {
    if (!peeked_) ahead_ = scan();
    peeked_ = true;
    return ahead_;
  }
  RibToken next() {
    peek();
    peeked_ = false;
    return ahead_;
  }
  [[nodiscard]] const std::string& name() const { return name_; }

 private:
  void skipSpaceAndComments() {
    while (pos_ < size_) {
      const char c = text_[pos_];
      if (c == '\n') ++line_;
      if (c == '#') {
        const void* newline = std::memchr(text_ + pos_, '\n', size_ - pos_);
        pos_ = newline ? std::size_t(static_cast<const char*>(newline) - text_) : size_;
      } else if (c == '\n' || isTextSpace(c)) {
        ++pos_;
      } else {
        return;
      }
    }
  }
  static bool isNameChar(char c) { return std::isalnum(static_cast<unsigned char>(c)) || c == '_'; }
  static bool endsNumber(char c) { return c == '\n' || isTextSpace(c) || c == '[' || c == ']' || c == '"' || c == '#'; }

  RibToken scan() {
    skipSpaceAndComments();
    RibToken t;
    t.line = line_;
    if (pos_ >= size_) return t;
    const char c = text_[pos_];
    const std::size_t start = pos_;
    if (c == '[' || c == ']') {
      ++pos_;
      t.kind = c == '[' ? RibToken::Kind::Open : RibToken::Kind::Close;
    } else if (c == '"') {
      t.kind = RibToken::Kind::String;
      for (++pos_; pos_ < size_ && text_[pos_] != '"'; ++pos_) {
        if (text_[pos_] == '\n') ++line_;
        if (text_[pos_] == '\\' && pos_ + 1 < size_) ++pos_;  // an escaped character, a quote included
      }
      if (pos_ >= size_) throw VolumeError(name_, atLine(t.line) + ": a string that never ends");
      t.text = std::string_view(text_ + start + 1, pos_ - start - 1);
      ++pos_;
    } else if (std::isalpha(static_cast<unsigned char>(c)) || c == '_') {
      t.kind = RibToken::Kind::Request;
      while (pos_ < size_ && isNameChar(text_[pos_])) ++pos_;
      t.text = std::string_view(text_ + start, pos_ - start);
    } else if (std::isdigit(static_cast<unsigned char>(c)) || c == '-' || c == '+' || c == '.') {
      t.kind = RibToken::Kind::Number;
      while (pos_ < size_ && !endsNumber(text_[pos_])) ++pos_;
      t.text = std::string_view(text_ + start, pos_ - start);
      if (!parseNumber(t.text, t.number)) throw VolumeError(name_, atLine(t.line) + ": " + quoted(t.text) + " is not a number");
    } else {
      const unsigned char byte = static_cast<unsigned char>(c);
      char hex[8];
      std::snprintf(hex, sizeof hex, "0x%02x", byte);
      throw VolumeError(name_, atLine(t.line) + ": unexpected " +
                                   (byte >= 0x20 && byte < 0x7f ? "character " + quoted(std::string_view(&c, 1))
                                                                : std::string("byte ") + hex + " (binary RIB is not read)"));
    }
    return t;
  }

  const char* text_;
  std::size_t size_, pos_ = 0;
  std::uint64_t line_ = 1;
  const std::string& name_;
  RibToken ahead_;
  bool peeked_ = false;
};

// --- RIB: statements ----------------------------------------------------------------------------

/// What a statement keeps of its arguments: bounded, so that a hostile file's million-number
/// array costs nothing (no request this reader interprets needs more).
constexpr std::size_t kKeptArgs = 64, kKeptNumbers = 64;

struct RibArg {
  enum class Kind { Number, String, Array };
  Kind kind = Kind::Number;
  double number = 0;
  std::string_view text;
  std::vector<double> numbers;  ///< an array's first kKeptNumbers numbers
  std::uint64_t length = 0;     ///< an array's item count
  bool strings = false;         ///< the array holds strings
};

struct RibStatement {
  std::string_view name;
  std::uint64_t line = 0;
  std::vector<RibArg> args;   ///< the first kKeptArgs, for the requests that are interpreted
  std::uint64_t argCount = 0;
};

RibArg readRibArray(RibLexer& lexer, const RibToken& open, bool keep) {
  RibArg a;
  a.kind = RibArg::Kind::Array;
  const std::string& name = lexer.name();
  for (;;) {
    const RibToken t = lexer.next();
    double value = t.number;
    switch (t.kind) {
      case RibToken::Kind::Close: return a;
      case RibToken::Kind::End: throw VolumeError(name, "truncated: the array opened on " + atLine(open.line) + " never closes");
      case RibToken::Kind::Open: throw VolumeError(name, atLine(t.line) + ": an array inside an array");
      case RibToken::Kind::String: a.strings = true; break;
      case RibToken::Kind::Request:  // nan and inf look like names; anything else has no place here
        if (!parseNumber(t.text, value))
          throw VolumeError(name, atLine(t.line) + ": " + quoted(t.text) + " inside the array of " + atLine(open.line) +
                                      " (is a ']' missing?)");
        [[fallthrough]];
      case RibToken::Kind::Number:
        if (keep && a.numbers.size() < kKeptNumbers) a.numbers.push_back(value);
        break;
    }
    ++a.length;
  }
}

/// The next statement, its arguments kept when `keep(name)`; an End statement at the end.
template <class Keep>
RibStatement readRibStatement(RibLexer& lexer, const Keep& keep) {
  const RibToken head = lexer.next();
  RibStatement s;
  s.line = head.line;
  if (head.kind == RibToken::Kind::End) return s;
  if (head.kind != RibToken::Kind::Request)
    throw VolumeError(lexer.name(), atLine(head.line) + ": expected a RIB request, found " +
                                        (head.kind == RibToken::Kind::Open    ? std::string("'['")
                                         : head.kind == RibToken::Kind::Close ? std::string("']'")
                                                                              : quoted(head.text)));
  s.name = head.text;
  const bool kept = keep(s.name);
  for (;;) {
    const RibToken::Kind next = lexer.peek().kind;
    if (next == RibToken::Kind::End || next == RibToken::Kind::Request) return s;
    const RibToken t = lexer.next();
    if (t.kind == RibToken::Kind::Close) throw VolumeError(lexer.name(), atLine(t.line) + ": ']' without '['");
    RibArg a;
    if (t.kind == RibToken::Kind::Open) {
      a = readRibArray(lexer, t, kept);
    } else {
      a.kind = t.kind == RibToken::Kind::String ? RibArg::Kind::String : RibArg::Kind::Number;
      a.number = t.number;
      a.text = t.text;
    }
    if (kept && s.args.size() < kKeptArgs) s.args.push_back(std::move(a));
    ++s.argCount;
  }
}

/// Counts the statements skipped by name, in the order first seen; past 16 names the rest are
/// counted together (a hostile file's many names must not grow the note without bound).
class SkippedStatements {
 public:
  void add(std::string_view name) {
    ++total_;
    for (auto& [kind, count] : kinds_)
      if (kind == name) return void(++count);
    if (kinds_.size() < kMaxKinds) kinds_.emplace_back(std::string(name), 1);
    else ++others_;
  }
  /// "3 RIB statements skipped: Display, Color (2)"; empty when none was.
  [[nodiscard]] std::string note() const {
    if (total_ == 0) return "";
    std::string s = plural(total_, "RIB statement", "RIB statements") + " skipped: ";
    for (std::size_t k = 0; k < kinds_.size(); ++k)
      s += (k ? ", " : "") + kinds_[k].first + (kinds_[k].second > 1 ? " (" + std::to_string(kinds_[k].second) + ")" : "");
    if (others_) s += ", " + std::to_string(others_) + " of other kinds";
    return s;
  }

 private:
  static constexpr std::size_t kMaxKinds = 16;
  std::vector<std::pair<std::string, std::uint64_t>> kinds_;
  std::uint64_t total_ = 0, others_ = 0;
};

// --- RIB: the interpreter -----------------------------------------------------------------------

/// Requests that are geometry (or bring geometry in) this subset cannot read: an error, never a
/// silent hole in the model.
bool isUnreadGeometry(std::string_view name) {
  static const char* const kUnread[] = {
      "PatchMesh", "NuPatch", "TrimCurve", "Sphere", "Cone", "Cylinder", "Hyperboloid", "Paraboloid", "Disk", "Torus",
      "Polygon", "GeneralPolygon", "PointsPolygons", "PointsGeneralPolygons", "SubdivisionMesh",
      "HierarchicalSubdivisionMesh", "Points", "Curves", "Blobby", "Procedural", "Geometry", "Volume", "ReadArchive",
      "ObjectBegin", "ObjectInstance", "MotionBegin"};
  return std::any_of(std::begin(kUnread), std::end(kUnread), [&](const char* n) { return name == n; });
}

bool isInterpreted(std::string_view name) {
  static const char* const kRead[] = {"Patch", "Basis", "Translate", "Rotate", "Scale", "ConcatTransform", "Transform",
                                      "Identity", "TransformBegin", "TransformEnd", "AttributeBegin", "AttributeEnd",
                                      "WorldBegin", "WorldEnd"};
  return std::any_of(std::begin(kRead), std::end(kRead), [&](const char* n) { return name == n; });
}

/// sin and cos of an angle in degrees, exact at multiples of 90: a quarter turn then maps axes
/// onto axes exactly, as a file that writes `Rotate 90` means.
void sinCosDegrees(double degrees, double& s, double& c) {
  constexpr double kPi = 3.14159265358979323846;
  const double r = std::remainder(degrees, 360.0);
  if (r == 0) s = 0, c = 1;
  else if (r == 90) s = 1, c = 0;
  else if (r == -90) s = -1, c = 0;
  else if (std::abs(r) == 180) s = 0, c = -1;
  else s = std::sin(r * kPi / 180.0), c = std::cos(r * kPi / 180.0);
}

/// The rotation by `degrees` about `axis` (unit), right-handed as RenderMan's RiRotate writes it
/// (Rotate 90 0 0 1 takes x to y), for column vectors.
glm::dmat4 rotation(double degrees, const glm::dvec3& a) {
  double s, c;
  sinCosDegrees(degrees, s, c);
  const glm::dmat3 cross(0, a.z, -a.y, -a.z, 0, a.x, a.y, -a.x, 0);  // columns of [a]x
  return glm::dmat4(c * glm::dmat3(1.0) + s * cross + (1 - c) * glm::outerProduct(a, a));
}

/// RiBezierBasis, as a RIB file writes it (row-major).
constexpr double kBezierBasis[16] = {-1, 3, -3, 1, 3, -6, 3, 0, -3, 3, 0, 0, 1, 0, 0, 0};

class RibReader {
 public:
  RibReader(const std::uint8_t* data, std::size_t size, const std::string& name, PatchBudget& budget)
      : lexer_(data, size, name), name_(name), budget_(budget) {}

  PatchSet read(PatchFileInfo& info) {
    for (;;) {
      const RibStatement s = readRibStatement(lexer_, isInterpreted);
      if (s.name.empty()) break;
      if (isUnreadGeometry(s.name))
        throw VolumeError(name_, at(s) + " is not read (the RIB subset reads Patch \"bicubic\" and \"bilinear\" only)");
      if (isInterpreted(s.name)) apply(s);
      else skipped_.add(s.name);
    }
    if (set_.patches.empty())
      throw VolumeError(name_, "holds no Patch (the RIB subset reads Patch \"bicubic\" and \"bilinear\" only)");
    if (const std::string note = skipped_.note(); !note.empty()) info.notes.push_back(note);
    if (!stack_.empty())
      info.notes.push_back(plural(stack_.size(), "block", "blocks") + " not closed at the end (the first: " +
                           std::string(stack_.front().opener) + " on " + atLine(stack_.front().line) + ")");
    return std::move(set_);
  }

 private:
  struct Block {
    glm::dmat4 transform;
    std::string_view opener;
    std::uint64_t line;
  };
  static constexpr std::size_t kMaxNesting = 1024;

  [[nodiscard]] std::string at(const RibStatement& s) const { return atLine(s.line) + ": " + std::string(s.name); }

  void apply(const RibStatement& s) {
    const std::string_view n = s.name;
    if (n == "Patch") return patch(s);
    if (n == "Basis") return basis(s);
    if (n == "TransformBegin" || n == "AttributeBegin" || n == "WorldBegin") return begin(s);
    if (n == "TransformEnd") return end(s, "TransformBegin");
    if (n == "AttributeEnd") return end(s, "AttributeBegin");
    if (n == "WorldEnd") return end(s, "WorldBegin");
    // Each transform request post-multiplies: it acts on the points before those already there.
    if (n == "Identity") {
      numbers(s, 0, "no arguments");
      transform_ = glm::dmat4(1.0);
    } else if (n == "Transform") {
      transform_ = matrix(s);
    } else if (n == "ConcatTransform") {
      transform_ = transform_ * matrix(s);
    } else if (n == "Translate") {
      numbers(s, 3, "3 numbers: x y z");
      glm::dmat4 t(1.0);
      t[3] = glm::dvec4(s.args[0].number, s.args[1].number, s.args[2].number, 1.0);
      transform_ = transform_ * t;
    } else if (n == "Scale") {
      numbers(s, 3, "3 numbers: x y z");
      transform_ = transform_ * glm::dmat4(glm::dmat3(s.args[0].number, 0, 0, 0, s.args[1].number, 0, 0, 0, s.args[2].number));
    } else if (n == "Rotate") {
      numbers(s, 4, "4 numbers: angle x y z");
      // Scaled by its largest component first, so that no length of it under- or overflows.
      const glm::dvec3 axis(s.args[1].number, s.args[2].number, s.args[3].number);
      const double largest = std::max(std::abs(axis.x), std::max(std::abs(axis.y), std::abs(axis.z)));
      if (!(largest > 0 && std::isfinite(largest))) throw VolumeError(name_, at(s) + " about an axis of no direction");
      transform_ = transform_ * rotation(s.args[0].number, glm::normalize(axis / largest));
    }
  }

  /// Throws unless the statement has exactly `count` plain numbers.
  void numbers(const RibStatement& s, std::size_t count, const char* takes) const {
    const bool ok = s.argCount == count && std::all_of(s.args.begin(), s.args.end(), [](const RibArg& a) { return a.kind == RibArg::Kind::Number; });
    if (!ok) throw VolumeError(name_, at(s) + " takes " + takes + ", not " + plural(s.argCount, "argument", "arguments"));
  }

  /// The column-vector matrix of a `[16]` argument: RIB writes it row-major for row vectors, its
  /// transpose, which is glm's column-major order as written.
  [[nodiscard]] glm::dmat4 matrix(const RibStatement& s) const {
    if (s.argCount != 1 || s.args[0].kind != RibArg::Kind::Array || s.args[0].strings || s.args[0].length != 16)
      throw VolumeError(name_, at(s) + " takes one array of 16 numbers" +
                                   (s.argCount == 1 && s.args[0].kind == RibArg::Kind::Array
                                        ? ", not of " + std::to_string(s.args[0].length) : std::string()));
    glm::dmat4 m;
    for (int k = 0; k < 16; ++k) m[k / 4][k % 4] = s.args[0].numbers[std::size_t(k)];
    return m;
  }

  void begin(const RibStatement& s) {
    numbers(s, 0, "no arguments");
    if (stack_.size() >= kMaxNesting) throw VolumeError(name_, at(s) + " nests deeper than " + std::to_string(kMaxNesting) + " blocks");
    stack_.push_back({transform_, s.name, s.line});
    // The transform before WorldBegin is the camera's: the model is in world space.
    if (s.name == "WorldBegin") transform_ = glm::dmat4(1.0);
  }

  void end(const RibStatement& s, std::string_view opener) {
    numbers(s, 0, "no arguments");
    if (stack_.empty()) throw VolumeError(name_, at(s) + " without a " + std::string(opener));
    if (stack_.back().opener != opener)
      throw VolumeError(name_, at(s) + " closes the " + std::string(stack_.back().opener) + " of " + atLine(stack_.back().line));
    transform_ = stack_.back().transform;
    stack_.pop_back();
  }

  [[nodiscard]] static bool isBezier(const RibArg& a) {
    if (a.kind == RibArg::Kind::String) return a.text == "bezier";
    return a.kind == RibArg::Kind::Array && !a.strings && a.length == 16 && std::equal(a.numbers.begin(), a.numbers.end(), kBezierBasis);
  }

  void basis(const RibStatement& s) {
    if (s.argCount != 4) throw VolumeError(name_, at(s) + " takes 4 arguments (ubasis ustep vbasis vstep), not " + std::to_string(s.argCount));
    for (std::size_t k : {0, 2}) {
      const RibArg& b = s.args[k];
      if (!isBezier(b))
        throw VolumeError(name_, at(s) + ": unknown RIB basis " +
                                     (b.kind == RibArg::Kind::String ? quoted(b.text) : std::string("(a matrix other than the Bezier basis)")) +
                                     ": the patches under it cannot be read (only \"bezier\")");
      // The step matters only to PatchMesh, which is not read; it must still be a number.
      const RibArg& step = s.args[k + 1];
      if (!(step.kind == RibArg::Kind::Number || (step.kind == RibArg::Kind::Array && step.length == 1 && !step.strings)))
        throw VolumeError(name_, at(s) + ": the " + (k == 0 ? "u" : "v") + " step is not a number");
    }
  }

  /// The "P" array of a Patch, after checking its type and parameter list; `degree` is 3 or 1.
  const RibArg& positions(const RibStatement& s, int& degree) const {
    if (s.args.empty() || s.args[0].kind != RibArg::Kind::String)
      throw VolumeError(name_, at(s) + " needs its type (\"bicubic\" or \"bilinear\") first");
    const std::string_view type = s.args[0].text;
    if (type != "bicubic" && type != "bilinear")
      throw VolumeError(name_, at(s) + " of type " + quoted(type) + " is not read (only \"bicubic\" and \"bilinear\")");
    degree = type == "bicubic" ? 3 : 1;
    if (s.argCount > kKeptArgs) throw VolumeError(name_, at(s) + " has " + std::to_string(s.argCount) + " arguments, more than the " + std::to_string(kKeptArgs) + " read");
    if (s.argCount % 2 == 0) throw VolumeError(name_, at(s) + " has a parameter without a value");
    const RibArg* p = nullptr;
    for (std::size_t k = 1; k < s.args.size(); k += 2) {
      if (s.args[k].kind != RibArg::Kind::String) throw VolumeError(name_, at(s) + ": parameter " + std::to_string(k / 2 + 1) + " has no name in quotes");
      std::string_view param = trimmed(s.args[k].text);  // an inline declaration ("vertex point P") ends in the name
      param.remove_prefix(std::min(param.size(), param.find_last_of(" \t") + 1));
      if (param == "Pw" || param == "Pz")
        throw VolumeError(name_, at(s) + " with \"" + std::string(param) + "\" is not read (only \"P\": rational and height-field patches are not supported)");
      if (param == "P") p = &s.args[k + 1];
    }
    if (!p) throw VolumeError(name_, at(s) + " \"" + std::string(type) + "\" has no \"P\"");
    const std::uint64_t points = std::uint64_t((degree + 1) * (degree + 1)), length = p->kind == RibArg::Kind::Array ? p->length : 1;
    if (p->kind != RibArg::Kind::Array || p->strings || length != 3 * points)
      throw VolumeError(name_, at(s) + " \"" + std::string(type) + "\" \"P\" has " + plural(length, "value", "values") + ", not " +
                                   std::to_string(3 * points) + " (" + std::to_string(points) + " points x y z)");
    return *p;
  }

  void patch(const RibStatement& s) {
    int degree = 0;
    // A projective transform would make the patch rational (other points, another surface): not read.
    const glm::dvec4 lastColumn(transform_[0][3], transform_[1][3], transform_[2][3], transform_[3][3]);
    const bool finiteColumn = std::isfinite(lastColumn.x) && std::isfinite(lastColumn.y) && std::isfinite(lastColumn.z) &&
                              std::isfinite(lastColumn.w);  // a NaN transform is named by the points it makes
    if (finiteColumn && lastColumn != glm::dvec4(0.0, 0.0, 0.0, 1.0))
      throw VolumeError(name_, at(s) + ": the patch's transform is projective (its last column is not 0 0 0 1): "
                               "the patches under it cannot be read");
    const RibArg& p = positions(s, degree);
    const std::string which = "patch " + std::to_string(set_.patches.size() + 1);
    budget_.take(patchBytes(degree, degree), which);
    BezierPatch out;
    out.degreeU = out.degreeV = degree;
    out.control.resize(std::size_t((degree + 1) * (degree + 1)));
    // RIB lists the points with u varying fastest: control(i, j) = P[j * (degree + 1) + i].
    for (int j = 0; j <= degree; ++j)
      for (int i = 0; i <= degree; ++i) {
        const std::size_t k = std::size_t(3 * (j * (degree + 1) + i));
        const glm::dvec3 point = glm::dvec3(transform_ * glm::dvec4(p.numbers[k], p.numbers[k + 1], p.numbers[k + 2], 1.0));
        if (!isFinite(point))
          throw VolumeError(name_, at(s) + ": " + which + " has a control point that is not finite (after its transform)");
        out.control[std::size_t(i * (degree + 1) + j)] = point;
      }
    // A mirroring transform turns dF/du x dF/dv inward; turning the patch over keeps it outward.
    if (glm::determinant(transform_) < 0) flipPatch(out);
    set_.patches.push_back(std::move(out));
  }

  RibLexer lexer_;
  const std::string& name_;
  PatchBudget& budget_;
  glm::dmat4 transform_{1.0};
  std::vector<Block> stack_;
  SkippedStatements skipped_;
  PatchSet set_;
};

// --- synthetic-patches --------------------------------------------------------------------------

/// The blossom of the degree-n Bezier curve pts[0], pts[stride], ... at the n parameters t: de
/// Casteljau with t[level] at each level.
glm::dvec3 blossom(const glm::dvec3* pts, std::size_t stride, int n, const double* t) {
  glm::dvec3 b[kMaxPatchDegree + 1];
  for (int k = 0; k <= n; ++k) b[k] = pts[std::size_t(k) * stride];
  for (int level = 0; level < n; ++level)
    for (int k = 0; k < n - level; ++k) b[k] = (1.0 - t[level]) * b[k] + t[level] * b[k + 1];
  return b[0];
}

/// The control points of the curve's piece over [a, b]: point i is the blossom at (a^(n-i), b^i).
/// Each piece comes from the original points, so no error builds up from piece to piece.
void curvePiece(const glm::dvec3* in, std::size_t inStride, int n, double a, double b, glm::dvec3* out, std::size_t outStride) {
  double t[kMaxPatchDegree];
  for (int i = 0; i <= n; ++i) {
    for (int k = 0; k < n; ++k) t[k] = k < n - i ? a : b;
    out[std::size_t(i) * outStride] = blossom(in, inStride, n, t);
  }
}

/// The patch restricted to [u0, u1] x [v0, v1], exactly: cut in u (each column j a curve), then in v.
BezierPatch subPatch(const BezierPatch& p, double u0, double u1, double v0, double v1) {
  const std::size_t row = std::size_t(p.degreeV + 1);
  std::vector<glm::dvec3> cutU(p.control.size());
  for (std::size_t j = 0; j < row; ++j) curvePiece(&p.control[j], row, p.degreeU, u0, u1, &cutU[j], row);
  BezierPatch q = p;
  for (int i = 0; i <= p.degreeU; ++i)
    curvePiece(&cutU[std::size_t(i) * row], 1, p.degreeV, v0, v1, &q.control[std::size_t(i) * row], 1);
  return q;
}

/// Every patch cut into k x k: sub-patch (a, b) of patch p at (p * k + a) * k + b, a along u.
PatchSet splitPatches(const PatchSet& set, int k) {
  PatchSet out;
  out.patches.reserve(set.patches.size() * std::size_t(k * k));
  for (const BezierPatch& p : set.patches)
    for (int a = 0; a < k; ++a)
      for (int b = 0; b < k; ++b) out.patches.push_back(subPatch(p, double(a) / k, double(a + 1) / k, double(b) / k, double(b + 1) / k));
  return out;
}

PatchSet makeSyntheticPatches(const std::string& spec, PatchBudget& budget) {
  const SyntheticSpec s = parseSyntheticSpec(spec, kSyntheticPrefix);
  if (s.shape != "teapot")
    throw VolumeError(spec, (s.shape.empty() ? std::string("missing shape name") : "unknown synthetic-patches shape " + quoted(s.shape)) +
                                " (expected teapot)");
  for (const auto& [key, value] : s.numbers)
    if (key != "split") throw VolumeError(spec, "unknown key " + quoted(key) + " for synthetic-patches:teapot (expected split)");
  const double split = s.number("split", 1);
  if (!(split >= 1 && split <= kMaxSplit) || split != std::floor(split))
    throw VolumeError(spec, "split must be a whole number in [1, " + std::to_string(kMaxSplit) + "]");
  const PatchSet teapot = utahTeapot();
  const std::uint64_t count = teapot.patches.size() * std::uint64_t(split * split);
  budget.check(double(count) * patchBytes(3, 3), plural(count, "patch", "patches"));
  return split == 1 ? teapot : splitPatches(teapot, int(split));
}

// --- files --------------------------------------------------------------------------------------

std::string patchFormatOf(const std::string& path, const RegularFile& file) {
  std::string format = formatByExtension(path);
  if (format.empty()) {
    const std::vector<std::uint8_t> head = file.readPrefix(kSniffBytes);
    if (looksLikeNewell(head.data(), head.size())) format = "newell";
  }
  if (format.empty())
    throw VolumeError(path, "not a patch file (expected .bpt, .rib, or Newell's format: a patch count, then lines of 16 "
                            "comma-separated indices)");
  return format;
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
    throw VolumeError(input, "not enough memory to read its patches");
  } catch (const std::exception& e) {
    throw VolumeError(input, e.what());
  }
}

/// What every reader ends with: the set validated, turned outward, and described.
void finish(PatchSet& set, const std::string& name, PatchFileInfo& info) {
  try {
    validatePatchSet(set);
  } catch (const std::invalid_argument& e) {
    throw VolumeError(name, e.what());
  }
  // Coordinates whose squares overflow would make every length, the camera and d0 infinite.
  const Bounds box = set.bounds();
  if (!(glm::length(box.hi - box.lo) < kMaxPatchExtent))
    throw VolumeError(name, "the patches span more than 1e100 units: coordinates that large are not read");
  info.turnedOutward = orientOutward(set);
  info.patches = set.patches.size();
  info.controlPoints = set.controlPointCount();
  for (const BezierPatch& p : set.patches) {
    info.maxDegreeU = std::max(info.maxDegreeU, p.degreeU);
    info.maxDegreeV = std::max(info.maxDegreeV, p.degreeV);
  }
}

}  // namespace

bool isPatchInput(const std::string& input) {
  if (isSyntheticPatches(input) || !formatByExtension(input).empty()) return true;
  try {
    const RegularFile file(input);
    const std::vector<std::uint8_t> head = file.readPrefix(kSniffBytes);
    return looksLikeNewell(head.data(), head.size());
  } catch (const VolumeError&) {
    return false;
  }
}

PatchSet loadPatches(const std::string& input, std::uint64_t maxMemory, PatchFileInfo* info) {
  if (isSyntheticPatches(input)) {
    PatchFileInfo local;
    PatchFileInfo& out = info ? *info : local;
    out = PatchFileInfo{};
    out.format = "synthetic-patches";
    return namingInput(input, [&] {
      PatchBudget budget(input, maxMemory, 0);
      PatchSet set = makeSyntheticPatches(input, budget);
      finish(set, input, out);
      return set;
    });
  }
  std::string format;
  const std::vector<std::uint8_t> bytes = namingInput(input, [&] {
    const RegularFile file(input);
    format = patchFormatOf(input, file);
    const PatchBudget fileFits(input, maxMemory, file.size());  // throws unless the file itself fits, before it is read
    return file.readAll();
  });
  return parsePatches(format, bytes.data(), bytes.size(), input, maxMemory, info);
}

PatchSet parsePatches(const std::string& format, const std::uint8_t* data, std::size_t size, const std::string& name,
                      std::uint64_t maxMemory, PatchFileInfo* info) {
  PatchFileInfo local;
  PatchFileInfo& out = info ? *info : local;
  out = PatchFileInfo{};
  static const std::uint8_t kNothing = 0;
  if (data == nullptr) {  // no bytes: the parsers still get a valid pointer
    data = &kNothing;
    size = 0;
  }
  return namingInput(name, [&] {
    PatchBudget budget(name, maxMemory, size);
    PatchSet set;
    if (format == "bpt") {
      out.format = "BPT";
      set = parseBpt(data, size, name, budget);
    } else if (format == "newell") {
      out.format = "Newell";
      set = parseNewell(data, size, name, budget, out);
    } else if (format == "rib") {
      out.format = "RIB";
      set = RibReader(data, size, name, budget).read(out);
    } else {
      throw VolumeError(name, "unknown patch format " + quoted(format) + " (expected bpt, newell or rib)");
    }
    finish(set, name, out);
    return set;
  });
}

}  // namespace isopoint
