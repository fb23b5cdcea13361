// NRRD reader (teem's format, http://teem.sourceforge.net/nrrd/format.html): attached .nrrd and
// detached .nhdr headers, raw and gzip encodings, single files, LIST and printf-style file series.
#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <sstream>

#include "volumes/load.h"

namespace isopoint {

namespace {

std::string trim(const std::string& s) {
  std::size_t a = s.find_first_not_of(" \t\r\n"), b = s.find_last_not_of(" \t\r\n");
  return a == std::string::npos ? std::string() : s.substr(a, b - a + 1);
}

std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return char(std::tolower(c)); });
  return s;
}

SampleType parseType(const std::string& path, const std::string& t) {
  static const std::map<std::string, SampleType> types = {
      {"signed char", SampleType::I8}, {"int8", SampleType::I8}, {"int8_t", SampleType::I8},
      {"uchar", SampleType::U8}, {"unsigned char", SampleType::U8}, {"uint8", SampleType::U8}, {"uint8_t", SampleType::U8},
      {"short", SampleType::I16}, {"short int", SampleType::I16}, {"signed short", SampleType::I16},
      {"signed short int", SampleType::I16}, {"int16", SampleType::I16}, {"int16_t", SampleType::I16},
      {"ushort", SampleType::U16}, {"unsigned short", SampleType::U16}, {"unsigned short int", SampleType::U16},
      {"uint16", SampleType::U16}, {"uint16_t", SampleType::U16},
      {"int", SampleType::I32}, {"signed int", SampleType::I32}, {"int32", SampleType::I32}, {"int32_t", SampleType::I32},
      {"uint", SampleType::U32}, {"unsigned int", SampleType::U32}, {"uint32", SampleType::U32}, {"uint32_t", SampleType::U32},
      {"float", SampleType::F32}, {"double", SampleType::F64}};
  auto it = types.find(lower(t));
  if (it == types.end()) throw VolumeError(path, "malformed NRRD header: unsupported type '" + t + "'");
  return it->second;
}

std::vector<double> parseNumbers(const std::string& path, const std::string& field, const std::string& text) {
  std::vector<double> out;
  std::istringstream in(text);
  std::string tok;
  while (in >> tok) {
    if (lower(tok) == "nan" || lower(tok) == "none") {
      out.push_back(NAN);
      continue;
    }
    char* end = nullptr;
    double v = std::strtod(tok.c_str(), &end);
    if (end == tok.c_str() || *end != '\0') throw VolumeError(path, "malformed NRRD header: bad number '" + tok + "' in " + field);
    out.push_back(v);
  }
  return out;
}

// "(a,b,c) (d,e,f) none" -> vectors (none -> NaN vector)
std::vector<glm::dvec3> parseVectors(const std::string& path, const std::string& field, const std::string& text) {
  std::vector<glm::dvec3> out;
  std::size_t i = 0;
  while (i < text.size()) {
    if (std::isspace(static_cast<unsigned char>(text[i]))) {
      ++i;
      continue;
    }
    if (text.compare(i, 4, "none") == 0) {
      out.emplace_back(NAN);
      i += 4;
      continue;
    }
    if (text[i] != '(') throw VolumeError(path, "malformed NRRD header: expected '(' in " + field);
    std::size_t j = text.find(')', i);
    if (j == std::string::npos) throw VolumeError(path, "malformed NRRD header: missing ')' in " + field);
    std::string inner = text.substr(i + 1, j - i - 1);
    std::replace(inner.begin(), inner.end(), ',', ' ');
    std::vector<double> v = parseNumbers(path, field, inner);
    if (v.size() != 3) throw VolumeError(path, "malformed NRRD header: " + field + " needs 3 components per vector");
    out.emplace_back(v[0], v[1], v[2]);
    i = j + 1;
  }
  return out;
}

}  // namespace

Grid readNrrd(const std::string& path) {
  std::vector<std::uint8_t> bytes = readFileBytes(path);
  std::size_t pos = 0;
  auto nextLine = [&](std::string& line) {
    if (pos >= bytes.size()) return false;
    std::size_t end = pos;
    while (end < bytes.size() && bytes[end] != '\n') ++end;
    line.assign(reinterpret_cast<const char*>(bytes.data()) + pos, end - pos);
    if (!line.empty() && line.back() == '\r') line.pop_back();
    pos = std::min(end + 1, bytes.size() + 1);
    return true;
  };
  std::string line;
  if (!nextLine(line) || line.rfind("NRRD000", 0) != 0) throw VolumeError(path, "not a NRRD file (missing NRRD000x magic)");
  std::map<std::string, std::string> fields;
  std::vector<std::string> listFiles;
  bool attached = true, inList = false;
  while (nextLine(line)) {
    if (inList) {
      if (!trim(line).empty()) listFiles.push_back(trim(line));
      continue;
    }
    if (line.empty()) break;  // attached data follows the blank line
    if (line[0] == '#') continue;
    if (line.find(":=") != std::string::npos) continue;  // key/value pairs carry no geometry
    std::size_t colon = line.find(": ");
    if (colon == std::string::npos) throw VolumeError(path, "malformed NRRD header line '" + line + "'");
    std::string key = lower(trim(line.substr(0, colon)));
    std::string value = trim(line.substr(colon + 2));
    if (key == "datafile") key = "data file";
    fields[key] = value;
    if (key == "data file") {
      attached = false;
      if (value.rfind("LIST", 0) == 0) inList = true;
    }
  }
  auto need = [&](const std::string& key) -> const std::string& {
    auto it = fields.find(key);
    if (it == fields.end()) throw VolumeError(path, "malformed NRRD header: missing '" + key + "' field");
    return it->second;
  };
  SampleType type = parseType(path, need("type"));
  std::vector<double> dimension = parseNumbers(path, "dimension", need("dimension"));
  std::vector<double> sizes = parseNumbers(path, "sizes", need("sizes"));
  if (dimension.size() != 1 || dimension[0] != double(sizes.size()))
    throw VolumeError(path, "malformed NRRD header: 'dimension' does not match the number of 'sizes'");
  // Leading non-spatial axes of size 1 (a scalar "kind") are dropped; 2D images get z = 1.
  while (sizes.size() > 3 && sizes.front() == 1) sizes.erase(sizes.begin());
  if (sizes.size() < 2 || sizes.size() > 3)
    throw VolumeError(path, "unsupported NRRD: " + std::to_string(sizes.size()) + " axes (a scalar 3D volume is needed)");
  for (double s : sizes)
    if (!(s >= 1) || s != std::floor(s) || s > 65536) throw VolumeError(path, "malformed NRRD header: bad size in 'sizes'");
  glm::ivec3 dims{static_cast<int>(sizes[0]), static_cast<int>(sizes[1]), sizes.size() == 3 ? static_cast<int>(sizes[2]) : 1};

  std::string encoding = lower(fields.count("encoding") ? fields["encoding"] : std::string("raw"));
  bool gzipped = encoding == "gzip" || encoding == "gz";
  if (!gzipped && encoding != "raw")
    throw VolumeError(path, "unsupported NRRD encoding '" + encoding + "' (raw and gzip are read)");
  bool big = false;
  if (fields.count("endian")) {
    std::string e = lower(fields["endian"]);
    if (e != "big" && e != "little") throw VolumeError(path, "malformed NRRD header: endian must be big or little");
    big = e == "big";
  } else if (sampleSize(type) > 1) {
    throw VolumeError(path, "malformed NRRD header: 'endian' is required for multi-byte types");
  }

  glm::dvec3 spacing(1.0), origin(0.0);
  if (fields.count("space directions")) {
    std::vector<glm::dvec3> dirs = parseVectors(path, "space directions", fields["space directions"]);
    std::vector<glm::dvec3> spatial;
    for (const glm::dvec3& d : dirs)
      if (!std::isnan(d.x)) spatial.push_back(d);
    if (spatial.size() != 3 && !(spatial.size() == 2 && dims.z == 1))
      throw VolumeError(path, "malformed NRRD header: 'space directions' needs one vector per spatial axis");
    for (std::size_t a = 0; a < spatial.size(); ++a) spacing[int(a)] = glm::length(spatial[a]);
  } else if (fields.count("spacings")) {
    std::vector<double> sp = parseNumbers(path, "spacings", fields["spacings"]);
    std::vector<double> finite;
    for (double s : sp)
      if (!std::isnan(s)) finite.push_back(std::abs(s));
    for (std::size_t a = 0; a < std::min<std::size_t>(3, finite.size()); ++a) spacing[int(a)] = finite[a];
  }
  if (fields.count("space origin")) {
    std::vector<glm::dvec3> o = parseVectors(path, "space origin", fields["space origin"]);
    if (o.size() != 1) throw VolumeError(path, "malformed NRRD header: 'space origin' needs one vector");
    origin = o[0];
  }
  for (int a = 0; a < 3; ++a)
    if (!(spacing[a] > 0) || !std::isfinite(spacing[a])) throw VolumeError(path, "malformed NRRD header: spacing must be positive");

  // Which files hold the data.
  std::filesystem::path dir = std::filesystem::path(path).parent_path();
  std::vector<std::string> files;
  if (!attached) {
    std::string df = fields["data file"];
    if (df.rfind("LIST", 0) == 0) {
      files = listFiles;
    } else if (df.find('%') != std::string::npos) {
      std::istringstream in(df);
      std::string fmt;
      long lo, hi, step;
      if (!(in >> fmt >> lo >> hi >> step) || step == 0 || (hi - lo) / step < 0 || (hi - lo) / step > 100000)
        throw VolumeError(path, "malformed NRRD header: bad 'data file' series '" + df + "'");
      for (long i = lo; step > 0 ? i <= hi : i >= hi; i += step) {
        char buf[4096];
        std::snprintf(buf, sizeof buf, fmt.c_str(), int(i));
        files.emplace_back(buf);
      }
    } else {
      files.push_back(df);
    }
    if (files.empty()) throw VolumeError(path, "malformed NRRD header: 'data file' names no file");
    for (std::string& f : files)
      if (!std::filesystem::path(f).is_absolute()) f = (dir / f).string();
  }
  long lineSkip = fields.count("line skip") ? std::stol(fields["line skip"]) : 0;
  long byteSkip = fields.count("byte skip") ? std::stol(fields["byte skip"]) : 0;

  const std::size_t count = std::size_t(dims.x) * dims.y * dims.z;
  const std::size_t expected = count * sampleSize(type);
  std::vector<std::uint8_t> payload;
  auto appendData = [&](std::vector<std::uint8_t> data, const std::string& source, std::size_t start) {
    for (long l = 0; l < lineSkip; ++l) {
      while (start < data.size() && data[start] != '\n') ++start;
      ++start;
    }
    if (start > data.size()) throw VolumeError(source, "NRRD data is truncated (line skip runs past the end)");
    data.erase(data.begin(), data.begin() + long(start));
    if (gzipped) data = gunzip(data, source);
    if (byteSkip == -1) {
      std::size_t share = expected / (attached ? 1 : files.size());
      if (data.size() < share) throw VolumeError(source, "NRRD data is truncated");
      data.erase(data.begin(), data.end() - long(share));
    } else if (byteSkip > 0) {
      if (std::size_t(byteSkip) > data.size()) throw VolumeError(source, "NRRD data is truncated (byte skip)");
      data.erase(data.begin(), data.begin() + byteSkip);
    }
    payload.insert(payload.end(), data.begin(), data.end());
  };
  if (attached) {
    appendData(bytes, path, std::min(pos, bytes.size()));
  } else {
    for (const std::string& f : files) appendData(readFileBytes(f), f, 0);
  }
  if (payload.size() < expected)
    throw VolumeError(attached || files.size() > 1 ? path : files[0],
                      "NRRD data is truncated: " + std::to_string(payload.size()) + " bytes, sizes need " +
                          std::to_string(expected));
  Grid g;
  g.dims = dims;
  g.spacing = spacing;
  g.origin = origin;
  g.values = decodeSamples(payload.data(), count, type, big);
  auto [lo, hi] = finiteRange(g.values);
  g.nominalMin = lo;
  g.nominalMax = hi;
  return g;
}

}  // namespace isopoint
