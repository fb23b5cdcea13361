// PLY (Greg Turk's polygon file format; http://paulbourke.net/dataformats/ply/): ASCII and binary
// in either byte order. The vertex element is read; the elements before it are passed over record
// by record (their list properties make records vary in size); those after it are not read at all.
#include <cstring>
#include <vector>

#include "volumes/load.h"
#include "volumes/point_formats.h"

namespace isopoint {

namespace {

enum class PlyEncoding { Ascii, BinaryLittleEndian, BinaryBigEndian };

struct PlyProperty {
  std::string name;
  SampleType type = SampleType::F32;      ///< the scalar's type, or the type of a list's items
  bool list = false;
  SampleType countType = SampleType::U8;  ///< a list's length type
};

struct PlyElement {
  std::string name;
  std::uint64_t count = 0;
  std::vector<PlyProperty> properties;
};

/// A parsed header, and where the vertex element keeps what a point needs.
struct PlyHeader {
  PlyEncoding encoding = PlyEncoding::Ascii;
  std::vector<PlyElement> elements;
  std::size_t vertex = 0;         ///< index of the vertex element
  std::size_t bodyOffset = 0;     ///< bytes of the header, end_header's newline included
  std::uint64_t headerLines = 0;
  int x = -1, y = -1, z = -1;     ///< property indices in the vertex element
  int nx = -1, ny = -1, nz = -1;  ///< all three, or none (-1)
  int value = -1;                 ///< the per-point value, or -1
  [[nodiscard]] const PlyElement& vertices() const { return elements[vertex]; }
};

// The names the PLY documents give each type (the original ones and the sized ones).
const std::pair<const char*, SampleType> kPlyTypes[] = {
    {"char", SampleType::I8},    {"int8", SampleType::I8},     {"uchar", SampleType::U8},   {"uint8", SampleType::U8},
    {"short", SampleType::I16},  {"int16", SampleType::I16},   {"ushort", SampleType::U16}, {"uint16", SampleType::U16},
    {"int", SampleType::I32},    {"int32", SampleType::I32},   {"uint", SampleType::U32},   {"uint32", SampleType::U32},
    {"float", SampleType::F32},  {"float32", SampleType::F32}, {"double", SampleType::F64}, {"float64", SampleType::F64}};

const char* plyTypeName(SampleType type) {
  switch (type) {
    case SampleType::I8: return "int8";
    case SampleType::U8: return "uint8";
    case SampleType::I16: return "int16";
    case SampleType::U16: return "uint16";
    case SampleType::I32: return "int32";
    case SampleType::U32: return "uint32";
    case SampleType::F32: return "float32";
    case SampleType::F64: return "float64";
  }
  return "?";
}

SampleType parsePlyType(std::string_view word, std::string_view line, const std::string& name) {
  for (const auto& [typeName, type] : kPlyTypes)
    if (word == typeName) return type;
  throw VolumeError(name, "unknown PLY property type " + quoted(word) + " in " + quoted(line));
}

const char* encodingName(PlyEncoding encoding) {
  switch (encoding) {
    case PlyEncoding::Ascii: return "PLY ASCII";
    case PlyEncoding::BinaryLittleEndian: return "PLY binary little-endian";
    case PlyEncoding::BinaryBigEndian: return "PLY binary big-endian";
  }
  return "PLY";
}

/// The least bytes one record of `e` takes: binary, every scalar and list length with empty
/// lists; text, one character and one separator per word.
std::uint64_t leastRecordBytes(const PlyElement& e, PlyEncoding encoding) {
  if (encoding == PlyEncoding::Ascii) return 2 * e.properties.size();
  std::uint64_t bytes = 0;
  for (const PlyProperty& p : e.properties) bytes += sampleSize(p.list ? p.countType : p.type);
  return bytes;
}

/// Refuses counts that the bytes after the header cannot hold, before anything is allocated.
void checkCountsFit(const PlyHeader& h, std::uint64_t fileSize, const std::string& name) {
  const std::uint64_t left = fileSize - h.bodyOffset;
  // A text file's last line may lack its newline.
  const std::uint64_t room = h.encoding == PlyEncoding::Ascii ? left + 1 : left;
  std::uint64_t total = 0;
  for (std::size_t i = 0; i <= h.vertex; ++i) {
    const PlyElement& e = h.elements[i];
    const std::uint64_t each = leastRecordBytes(e, h.encoding);
    std::uint64_t bytes = 0;
    const bool overflow = __builtin_mul_overflow(e.count, each, &bytes) || __builtin_add_overflow(total, bytes, &total);
    if (overflow || total > room)
      throw VolumeError(name, "truncated or a lying count: element '" + e.name + "' (" + std::to_string(e.count) +
                                  " records of at least " + std::to_string(each) + " bytes)" +
                                  (i > 0 ? " and those before it" : "") + " need " +
                                  (overflow ? std::string("2^64 or more") : "at least " + std::to_string(total)) +
                                  " bytes, the file has " + std::to_string(left) + " after its header");
  }
}

int propertyIndex(const PlyElement& e, const char* property) {
  for (std::size_t i = 0; i < e.properties.size(); ++i)
    if (e.properties[i].name == property) return e.properties[i].list ? -2 : int(i);
  return -1;
}

/// Finds x, y, z (required), nx, ny, nz (all or none) and the value property in the vertex element.
void findVertexRoles(PlyHeader& h, const std::string& name) {
  const PlyElement& v = h.vertices();
  int* required[] = {&h.x, &h.y, &h.z};
  const char* names[] = {"x", "y", "z"};
  for (int i = 0; i < 3; ++i) {
    *required[i] = propertyIndex(v, names[i]);
    if (*required[i] == -1)
      throw VolumeError(name, std::string("the vertex element has no '") + names[i] + "' property (a point needs x, y and z)");
    if (*required[i] == -2) throw VolumeError(name, std::string("vertex property '") + names[i] + "' is a list, not a number");
  }
  const int nx = propertyIndex(v, "nx"), ny = propertyIndex(v, "ny"), nz = propertyIndex(v, "nz");
  if (nx >= 0 && ny >= 0 && nz >= 0) {
    h.nx = nx;
    h.ny = ny;
    h.nz = nz;
  }
  for (const char* valueName : {"value", "intensity", "confidence", "quality", "scalar"}) {
    const int index = propertyIndex(v, valueName);
    if (index >= 0) {
      h.value = index;
      return;
    }
  }
}

/// One header line after its keyword: the words it must have, or a message naming the line.
std::vector<std::string_view> headerWords(Words& words, std::size_t expected, std::string_view line, const char* form,
                                          const std::string& name) {
  std::vector<std::string_view> out;
  for (std::string_view word; words.next(word);) {
    if (out.size() == expected) throw VolumeError(name, "malformed PLY header line " + quoted(line) + " (expected " + form + ")");
    out.push_back(word);
  }
  if (out.size() != expected) throw VolumeError(name, "malformed PLY header line " + quoted(line) + " (expected " + form + ")");
  return out;
}

void addProperty(PlyHeader& h, Words& words, std::string_view line, const std::string& name) {
  if (h.elements.empty()) throw VolumeError(name, "PLY property before any element: " + quoted(line));
  PlyElement& e = h.elements.back();
  PlyProperty p;
  std::string_view first;
  Words peek = words;
  if (peek.next(first) && first == "list") {
    const auto w = headerWords(words, 4, line, "property list COUNT_TYPE ITEM_TYPE NAME", name);
    p.list = true;
    p.countType = parsePlyType(w[1], line, name);
    if (p.countType == SampleType::F32 || p.countType == SampleType::F64)
      throw VolumeError(name, "a PLY list length must have an integer type: " + quoted(line));
    p.type = parsePlyType(w[2], line, name);
    p.name = std::string(w[3]);
  } else {
    const auto w = headerWords(words, 2, line, "property TYPE NAME", name);
    p.type = parsePlyType(w[0], line, name);
    p.name = std::string(w[1]);
  }
  for (const PlyProperty& other : e.properties)
    if (other.name == p.name) throw VolumeError(name, "element '" + e.name + "' declares property '" + p.name + "' twice");
  e.properties.push_back(std::move(p));
}

PlyEncoding parseFormat(Words& words, std::string_view line, const std::string& name) {
  const auto w = headerWords(words, 2, line, "format ENCODING 1.0", name);
  if (w[1] != "1.0") throw VolumeError(name, "unsupported PLY version " + quoted(w[1]) + " (isopoint reads 1.0)");
  if (w[0] == "ascii") return PlyEncoding::Ascii;
  if (w[0] == "binary_little_endian") return PlyEncoding::BinaryLittleEndian;
  if (w[0] == "binary_big_endian") return PlyEncoding::BinaryBigEndian;
  throw VolumeError(name, "unknown PLY format " + quoted(w[0]) + " (ascii, binary_little_endian or binary_big_endian)");
}

PlyHeader readPlyHeader(const std::uint8_t* head, std::size_t headSize, std::uint64_t fileSize, const std::string& name) {
  const std::size_t limit = std::min(headSize, kMaxPointHeaderBytes);
  const bool partial = limit < fileSize;  // only the first bytes of a longer file are here
  TextLines lines(head, limit);
  std::string_view line;
  if (!lines.next(line) || line != "ply") throw VolumeError(name, "not a PLY file (its first line is not 'ply')");
  PlyHeader h;
  bool format = false, ended = false, vertex = false;
  while (!ended && lines.next(line)) {
    if (partial && lines.offset() == limit && head[limit - 1] != '\n') break;  // a line cut by the limit
    Words words(line);
    std::string_view keyword;
    if (!words.next(keyword) || keyword == "comment" || keyword == "obj_info") continue;
    if (keyword == "end_header") {
      (void)headerWords(words, 0, line, "end_header alone", name);
      ended = true;
    } else if (keyword == "format") {
      if (format) throw VolumeError(name, "PLY header has two format lines");
      h.encoding = parseFormat(words, line, name);
      format = true;
    } else if (keyword == "element") {
      const auto w = headerWords(words, 2, line, "element NAME COUNT", name);
      PlyElement e;
      e.name = std::string(w[0]);
      if (!parseCount(w[1], e.count))
        throw VolumeError(name, "element '" + e.name + "' count " + quoted(w[1]) + " is not a whole number below 2^64");
      if (e.name == "vertex") {
        if (vertex) throw VolumeError(name, "PLY header has two vertex elements");
        vertex = true;
        h.vertex = h.elements.size();
      }
      h.elements.push_back(std::move(e));
    } else if (keyword == "property") {
      addProperty(h, words, line, name);
    } else {
      throw VolumeError(name, "unknown PLY header line " + quoted(line));
    }
  }
  if (!ended && partial)
    throw VolumeError(name, "PLY header longer than " + std::to_string(kMaxPointHeaderBytes) + " bytes (no end_header in sight)");
  if (!ended) throw VolumeError(name, "truncated PLY header: no end_header");
  if (!format) throw VolumeError(name, "PLY header has no format line");
  if (!vertex) throw VolumeError(name, "PLY file has no vertex element");
  for (std::size_t i = 0; i < h.vertex; ++i)
    if (h.elements[i].properties.empty())
      throw VolumeError(name, "element '" + h.elements[i].name + "' before the vertex element has no properties");
  h.bodyOffset = lines.offset();
  h.headerLines = lines.lineNumber();
  findVertexRoles(h, name);
  checkCountsFit(h, fileSize, name);
  return h;
}

PointFileInfo describe(const PlyHeader& h) {
  PointFileInfo info;
  info.format = encodingName(h.encoding);
  info.count = h.vertices().count;
  for (const PlyProperty& p : h.vertices().properties)
    info.properties.push_back(p.list ? p.name + " list " + plyTypeName(p.countType) + " " + plyTypeName(p.type)
                                     : p.name + " " + plyTypeName(p.type));
  info.normals = h.nx >= 0;
  if (h.value >= 0) info.notes.push_back("per-point values from '" + h.vertices().properties[std::size_t(h.value)].name + "'");
  std::string others;
  for (std::size_t i = 0; i < h.elements.size(); ++i)
    if (i != h.vertex) others += (others.empty() ? "" : ", ") + h.elements[i].name + " " + std::to_string(h.elements[i].count);
  const std::size_t skipped = h.elements.size() - 1;
  if (skipped) info.notes.push_back(std::to_string(skipped) + " other element" + (skipped > 1 ? "s" : "") + " skipped (" + others + ")");
  return info;
}

template <class T>
T loadSwapped(const std::uint8_t* p, bool swap) {
  std::uint8_t b[sizeof(T)];
  std::memcpy(b, p, sizeof(T));
  if (swap)
    for (std::size_t i = 0; i < sizeof(T) / 2; ++i) std::swap(b[i], b[sizeof(T) - 1 - i]);
  T v;
  std::memcpy(&v, b, sizeof(T));
  return v;
}

double decodeScalar(const std::uint8_t* p, SampleType type, bool swap) {
  switch (type) {
    case SampleType::I8: return loadSwapped<std::int8_t>(p, false);
    case SampleType::U8: return *p;
    case SampleType::I16: return loadSwapped<std::int16_t>(p, swap);
    case SampleType::U16: return loadSwapped<std::uint16_t>(p, swap);
    case SampleType::I32: return loadSwapped<std::int32_t>(p, swap);
    case SampleType::U32: return loadSwapped<std::uint32_t>(p, swap);
    case SampleType::F32: return loadSwapped<float>(p, swap);
    case SampleType::F64: return loadSwapped<double>(p, swap);
  }
  return 0;
}

/// Binary records, front to back: each property's scalar as a double (lists are passed over).
class BinaryRecords {
 public:
  BinaryRecords(const std::uint8_t* begin, const std::uint8_t* end, bool bigEndian, const std::string& name)
      : p_(begin), end_(end), swap_(bigEndian != (__BYTE_ORDER__ == __ORDER_BIG_ENDIAN__)), name_(name) {}

  /// Record `index` of `e`; `scalars` (one slot per property) may be null to pass it over.
  void read(const PlyElement& e, std::uint64_t index, double* scalars) {
    for (std::size_t i = 0; i < e.properties.size(); ++i) {
      const PlyProperty& p = e.properties[i];
      if (!p.list) {
        need(sampleSize(p.type), e, index);
        if (scalars) scalars[i] = decodeScalar(p_, p.type, swap_);
        p_ += sampleSize(p.type);
        continue;
      }
      need(sampleSize(p.countType), e, index);
      const double length = decodeScalar(p_, p.countType, swap_);
      p_ += sampleSize(p.countType);
      if (length < 0)
        throw VolumeError(name_, e.name + " " + std::to_string(index) + ": list '" + p.name + "' has a negative length");
      need(std::size_t(length) * sampleSize(p.type), e, index);  // a length is at most 2^32: no overflow
      p_ += std::size_t(length) * sampleSize(p.type);
    }
  }
  /// All records of an element before the vertex element.
  void skip(const PlyElement& e) {
    bool lists = false;
    for (const PlyProperty& p : e.properties) lists = lists || p.list;
    if (lists) {
      for (std::uint64_t i = 0; i < e.count; ++i) read(e, i, nullptr);
      return;
    }
    const std::uint64_t bytes = e.count * leastRecordBytes(e, PlyEncoding::BinaryLittleEndian);  // checked with the header
    if (bytes > std::uint64_t(end_ - p_)) throw VolumeError(name_, "truncated: element '" + e.name + "' runs past the end of the file");
    p_ += bytes;
  }

 private:
  void need(std::size_t bytes, const PlyElement& e, std::uint64_t index) const {
    if (bytes > std::size_t(end_ - p_))
      throw VolumeError(name_, "truncated: " + e.name + " " + std::to_string(index) + " runs past the end of the file");
  }
  const std::uint8_t* p_;
  const std::uint8_t* end_;
  bool swap_;
  const std::string& name_;
};

/// ASCII records, one per line (blank lines are passed over): each property's scalar as a double.
class TextRecords {
 public:
  TextRecords(const std::uint8_t* begin, std::size_t size, std::uint64_t firstLine, const std::string& name)
      : lines_(begin, size, firstLine), name_(name) {}

  /// Record `index` of `e`; `scalars` (one slot per property) may be null to pass it over.
  void read(const PlyElement& e, std::uint64_t index, double* scalars) {
    std::string_view line;
    do {
      if (!lines_.next(line))
        throw VolumeError(name_, "truncated: the file ends before " + e.name + " " + std::to_string(index) + " of " +
                                     std::to_string(e.count));
    } while (isBlank(line));
    Words words(line);
    std::string_view word;
    for (std::size_t i = 0; i < e.properties.size(); ++i) {
      const PlyProperty& p = e.properties[i];
      if (!words.next(word)) throw error(e, index, "has fewer values than its " + std::to_string(e.properties.size()) + " properties");
      if (p.list) {
        std::uint64_t length = 0;
        if (!parseCount(word, length)) throw error(e, index, "list '" + p.name + "' length " + quoted(word) + " is not a whole number");
        for (std::uint64_t item = 0; item < length; ++item)
          if (!words.next(word)) throw error(e, index, "list '" + p.name + "' has fewer items than its length " + std::to_string(length));
        continue;
      }
      double v = 0;
      if (!parseNumber(word, v)) throw error(e, index, "property '" + p.name + "': " + quoted(word) + " is not a number");
      if (scalars) scalars[i] = v;
    }
    if (words.countRest() != 0) throw error(e, index, "has more values than its " + std::to_string(e.properties.size()) + " properties");
  }
  /// All records of an element before the vertex element.
  void skip(const PlyElement& e) {
    for (std::uint64_t i = 0; i < e.count; ++i) read(e, i, nullptr);
  }

 private:
  [[nodiscard]] VolumeError error(const PlyElement& e, std::uint64_t index, const std::string& what) const {
    return VolumeError(name_, e.name + " " + std::to_string(index) + " (line " + std::to_string(lines_.lineNumber()) + ") " + what);
  }
  TextLines lines_;
  const std::string& name_;
};

template <class Records>
PointCloud readVertices(const PlyHeader& h, Records& records, const std::string& name, PointFileInfo& info) {
  for (std::size_t i = 0; i < h.vertex; ++i) records.skip(h.elements[i]);
  const PlyElement& v = h.vertices();
  const bool normals = h.nx >= 0, values = h.value >= 0;
  PointSink sink(v.count, normals, values);
  std::vector<double> s(v.properties.size());
  for (std::uint64_t i = 0; i < v.count; ++i) {
    records.read(v, i, s.data());
    if (!sink.addPosition({s[h.x], s[h.y], s[h.z]}))
      throw VolumeError(name, "vertex " + std::to_string(i) + " has a non-finite coordinate");
    if (normals) sink.addNormal({s[h.nx], s[h.ny], s[h.nz]}, [i] { return "vertex " + std::to_string(i); });
    if (values) sink.addValue(s[h.value]);
  }
  PointCloud cloud = sink.finish(info);
  if (values) cloud.valueName = v.properties[std::size_t(h.value)].name;
  return cloud;
}

}  // namespace

PointFileInfo inspectPly(const std::uint8_t* head, std::size_t headSize, std::uint64_t fileSize, const std::string& name) {
  return describe(readPlyHeader(head, headSize, fileSize, name));
}

PointCloud parsePly(const std::uint8_t* data, std::size_t size, const std::string& name, const PointLoadOptions& options,
                    PointFileInfo& info) {
  const PlyHeader h = readPlyHeader(data, size, size, name);
  checkPointBudget(name, h.vertices().count, size, options);
  info = describe(h);
  if (h.encoding == PlyEncoding::Ascii) {
    TextRecords records(data + h.bodyOffset, size - h.bodyOffset, h.headerLines + 1, name);
    return readVertices(h, records, name, info);
  }
  BinaryRecords records(data + h.bodyOffset, data + size, h.encoding == PlyEncoding::BinaryBigEndian, name);
  return readVertices(h, records, name, info);
}

}  // namespace isopoint
