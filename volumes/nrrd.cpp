// NRRD reader (teem's format, http://teem.sourceforge.net/nrrd/format.html): attached .nrrd and
// detached .nhdr headers, raw and gzip encodings, single files, LIST and printf-style file series.
#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <sstream>

#include "volumes/formats.h"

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

ParsedHeader parseNrrdHeader(const std::string& path, const std::uint8_t* bytes, std::size_t size) {
  std::size_t pos = 0;
  auto nextLine = [&](std::string& line) {
    if (pos >= size) return false;
    std::size_t end = pos;
    while (end < size && bytes[end] != '\n') ++end;
    if (end - pos > 1 << 16) throw VolumeError(path, "malformed NRRD header: a line longer than 64 KiB");
    line.assign(reinterpret_cast<const char*>(bytes) + pos, end - pos);
    if (!line.empty() && line.back() == '\r') line.pop_back();
    pos = end + 1;
    return true;
  };
  std::string line;
  if (!nextLine(line) || line.rfind("NRRD000", 0) != 0) throw VolumeError(path, "not a NRRD file (missing NRRD000x magic)");
  std::map<std::string, std::string> fields;
  std::vector<std::string> listFiles;
  bool attached = true, inList = false, sawBlank = false;
  while (nextLine(line)) {
    if (inList) {
      if (!trim(line).empty()) listFiles.push_back(trim(line));
      if (listFiles.size() > 1000000) throw VolumeError(path, "malformed NRRD header: more than a million data files");
      continue;
    }
    if (line.empty()) {
      sawBlank = true;
      break;  // attached data follows the blank line
    }
    if (line[0] == '#') continue;
    if (line.find(":=") != std::string::npos) continue;  // key/value pairs carry no geometry
    std::size_t colon = line.find(": ");
    if (colon == std::string::npos) throw VolumeError(path, "malformed NRRD header line '" + line.substr(0, 80) + "'");
    std::string key = lower(trim(line.substr(0, colon)));
    std::string value = trim(line.substr(colon + 2));
    if (key == "datafile") key = "data file";
    fields[key] = value;
    if (key == "data file") {
      attached = false;
      if (value.rfind("LIST", 0) == 0) inList = true;
    }
  }
  if (attached && !sawBlank) throw VolumeError(path, "truncated: the NRRD header has no blank line before the data");
  auto need = [&](const std::string& key) -> const std::string& {
    auto it = fields.find(key);
    if (it == fields.end()) throw VolumeError(path, "malformed NRRD header: missing '" + key + "' field");
    return it->second;
  };
  ParsedHeader out;
  VolumeHeader& h = out.header;
  h.format = "NRRD";
  const SampleType type = parseType(path, need("type"));
  out.type = type;
  h.sampleType = sampleTypeName(type);
  std::vector<double> dimension = parseNumbers(path, "dimension", need("dimension"));
  std::vector<double> sizes = parseNumbers(path, "sizes", need("sizes"));
  if (dimension.size() != 1 || dimension[0] != double(sizes.size()))
    throw VolumeError(path, "malformed NRRD header: 'dimension' does not match the number of 'sizes'");
  // Leading non-spatial axes of size 1 (a scalar "kind") are dropped; 2D images get z = 1.
  const std::size_t droppedAxes = [&] {
    std::size_t n = 0;
    while (sizes.size() - n > 3 && sizes[n] == 1) ++n;
    return n;
  }();
  sizes.erase(sizes.begin(), sizes.begin() + long(droppedAxes));
  if (sizes.size() < 2 || sizes.size() > 3)
    throw VolumeError(path, "unsupported NRRD: " + std::to_string(sizes.size()) + " axes (a scalar 3D volume is needed)");
  for (double s : sizes)
    if (!(s >= 1) || s != std::floor(s) || s > double(1 << 20))
      throw VolumeError(path, "malformed NRRD header: bad size in 'sizes' (whole numbers in 1..1048576)");
  h.dims = glm::ivec3{int(sizes[0]), int(sizes[1]), sizes.size() == 3 ? int(sizes[2]) : 1};
  out.sampleBytes = checkedSampleBytes(path, std::uint64_t(h.dims.x), std::uint64_t(h.dims.y), std::uint64_t(h.dims.z),
                                       sampleSize(type));

  std::string encoding = lower(fields.count("encoding") ? fields["encoding"] : std::string("raw"));
  const bool gzipped = encoding == "gzip" || encoding == "gz";
  if (!gzipped && encoding != "raw")
    throw VolumeError(path, "unsupported NRRD encoding '" + encoding + "' (raw and gzip are read)");
  h.encoding = gzipped ? "gzip" : "raw";
  if (fields.count("endian")) {
    std::string e = lower(fields["endian"]);
    if (e != "big" && e != "little") throw VolumeError(path, "malformed NRRD header: endian must be big or little");
    out.bigEndian = e == "big";
  } else if (sampleSize(type) > 1) {
    throw VolumeError(path, "malformed NRRD header: 'endian' is required for multi-byte types");
  }

  // Patient space: RAS is kept, LPS (and its scanner variants) turned into RAS by negating x, y.
  glm::dvec3 toRas(1.0);
  if (fields.count("space")) {
    const std::string sp = lower(fields["space"]);
    if (sp == "right-anterior-superior" || sp == "ras" || sp == "scanner-xyz") h.space = "RAS";
    else if (sp == "left-posterior-superior" || sp == "lps") h.space = "RAS", toRas = glm::dvec3(-1, -1, 1);
    else if (sp == "left-anterior-superior" || sp == "las") h.space = "RAS", toRas = glm::dvec3(-1, 1, 1);
    else h.notes.push_back("NRRD space '" + fields["space"] + "' is kept as given, not as patient coordinates");
  }
  if (fields.count("space directions")) {
    std::vector<glm::dvec3> dirs = parseVectors(path, "space directions", fields["space directions"]);
    std::vector<glm::dvec3> spatial;
    for (const glm::dvec3& d : dirs)
      if (!std::isnan(d.x)) spatial.push_back(d);
    if (spatial.size() != 3 && !(spatial.size() == 2 && h.dims.z == 1))
      throw VolumeError(path, "malformed NRRD header: 'space directions' needs one vector per spatial axis");
    for (std::size_t a = 0; a < spatial.size(); ++a) {
      const double len = glm::length(spatial[a]);
      if (!std::isfinite(len) || !(len > 0)) throw VolumeError(path, "malformed NRRD header: a space direction is zero or not finite");
      h.spacing[int(a)] = len;
      h.directions[int(a)] = toRas * spatial[a] / len;
    }
    h.orientationSource = "space directions";
  } else if (fields.count("spacings")) {
    std::vector<double> sp = parseNumbers(path, "spacings", fields["spacings"]);
    std::vector<double> spatial(sp.begin() + long(std::min(droppedAxes, sp.size())), sp.end());
    for (std::size_t a = 0; a < std::min<std::size_t>(3, spatial.size()); ++a) {
      if (std::isnan(spatial[a])) throw VolumeError(path, "malformed NRRD header: spacing " + std::to_string(a) + " is NaN");
      h.spacing[int(a)] = std::abs(spatial[a]);
    }
  }
  if (fields.count("space origin")) {
    std::vector<glm::dvec3> o = parseVectors(path, "space origin", fields["space origin"]);
    if (o.size() != 1 || !std::isfinite(o[0].x) || !std::isfinite(o[0].y) || !std::isfinite(o[0].z))
      throw VolumeError(path, "malformed NRRD header: 'space origin' needs one finite vector");
    h.origin = toRas * o[0];
  }
  for (int a = 0; a < 3; ++a)
    if (!(h.spacing[a] > 0) || !std::isfinite(h.spacing[a]))
      throw VolumeError(path, "malformed NRRD header: spacing must be finite and positive");

  auto integerField = [&](const char* key) -> std::int64_t {
    if (!fields.count(key)) return 0;
    std::vector<double> v = parseNumbers(path, key, fields[key]);
    if (v.size() != 1 || v[0] != std::floor(v[0]) || v[0] < -1 || v[0] > 1e15)
      throw VolumeError(path, std::string("malformed NRRD header: bad '") + key + "'");
    return std::int64_t(v[0]);
  };
  const std::int64_t lineSkip = integerField("line skip"), byteSkip = integerField("byte skip");
  if (lineSkip < 0) throw VolumeError(path, "malformed NRRD header: 'line skip' must not be negative");
  if (byteSkip == -1 && gzipped) throw VolumeError(path, "malformed NRRD header: 'byte skip: -1' is only for raw encoding");

  // Which files hold the data: each holds an equal share of the samples.
  std::filesystem::path dir = std::filesystem::path(path).parent_path();
  std::vector<std::string> files, written;  // resolved, and as the header wrote them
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
      // One integer conversion, nothing else: a hostile format string must not reach snprintf.
      std::size_t pct = fmt.find('%');
      std::size_t conv = fmt.find_first_of("dioux", pct + 1);
      if (conv == std::string::npos || fmt.find('%', conv) != std::string::npos ||
          fmt.find_first_not_of("0123456789", pct + 1) != conv)
        throw VolumeError(path, "malformed NRRD header: 'data file' pattern needs exactly one %d");
      // A width the header may ask for: printf pads to it (a width of 999999999 ran for minutes).
      if (conv - pct - 1 > 2)
        throw VolumeError(path, "malformed NRRD header: the field width of '" + fmt + "' is over 99 digits");
      if (std::uint64_t((hi - lo) / step + 1) > std::uint64_t(out.header.dims.z))
        throw VolumeError(path, "malformed NRRD header: 'data file' series '" + df + "' names " + std::to_string((hi - lo) / step + 1) +
                                    " files, more than the " + std::to_string(out.header.dims.z) + " slices of the volume");
      for (long i = lo; step > 0 ? i <= hi : i >= hi; i += step) {
        char buf[4096];
        std::snprintf(buf, sizeof buf, fmt.c_str(), int(i));
        files.emplace_back(buf);
      }
    } else {
      files.push_back(df);
    }
    if (files.empty()) throw VolumeError(path, "malformed NRRD header: 'data file' names no file");
    written = files;
    for (std::string& f : files)
      if (!std::filesystem::path(f).is_absolute()) f = (dir / f).string();
  } else {
    files.push_back(path);
  }
  if (out.sampleBytes % files.size() != 0)
    throw VolumeError(path, "malformed NRRD header: " + std::to_string(files.size()) + " data files cannot share " +
                                std::to_string(out.sampleBytes) + " sample bytes equally");
  const std::uint64_t share = out.sampleBytes / files.size();
  for (std::size_t i = 0; i < files.size(); ++i) {
    const std::string& f = files[i];
    DataPart part;
    part.path = f;
    if (!attached) {
      part.owner = path;
      part.role = "its data file '" + written[i] + "'";
    }
    part.offset = attached ? pos : 0;
    part.lineSkip = lineSkip;
    part.gzip = gzipped;
    part.fromEnd = byteSkip == -1;
    part.skipDecoded = byteSkip > 0 ? std::uint64_t(byteSkip) : 0;
    part.length = share;
    out.parts.push_back(part);
  }
  return out;
}

OpenedVolume openNrrd(const std::string& path) {
  std::vector<std::uint8_t> prefix = readFilePrefix(path, std::size_t(16) << 20);
  return openParsed(parseNrrdHeader(path, prefix.data(), prefix.size()));
}

}  // namespace isopoint
