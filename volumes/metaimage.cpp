// MetaImage (ITK): `.mha` (header and data in one file, ElementDataFile = LOCAL) and `.mhd` with a
// separate data file. A text header of `Key = Value` lines; the last one is ElementDataFile.
#include <cmath>
#include <filesystem>
#include <map>
#include <sstream>

#include "volumes/formats.h"

namespace isopoint {

namespace {

std::string trim(const std::string& s) {
  std::size_t a = s.find_first_not_of(" \t\r"), b = s.find_last_not_of(" \t\r");
  return a == std::string::npos ? std::string() : s.substr(a, b - a + 1);
}

std::vector<double> numbers(const std::string& text, const std::string& key, const std::string& path) {
  std::istringstream in(text);
  std::vector<double> out;
  std::string word;
  while (in >> word) {
    std::size_t used = 0;
    double v;
    try {
      v = std::stod(word, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used != word.size() || !std::isfinite(v)) throw VolumeError(path, key + ": not a finite number: '" + word + "'");
    out.push_back(v);
  }
  return out;
}

SampleType elementType(const std::string& name, const std::string& path) {
  static const std::map<std::string, SampleType> types = {
      {"MET_CHAR", SampleType::I8},   {"MET_UCHAR", SampleType::U8},  {"MET_SHORT", SampleType::I16},
      {"MET_USHORT", SampleType::U16}, {"MET_INT", SampleType::I32},   {"MET_UINT", SampleType::U32},
      {"MET_FLOAT", SampleType::F32}, {"MET_DOUBLE", SampleType::F64}};
  auto it = types.find(name);
  if (it == types.end()) throw VolumeError(path, "ElementType '" + name + "' is not supported (MET_CHAR ... MET_DOUBLE)");
  return it->second;
}

bool isTrue(const std::string& v) { return v == "True" || v == "true" || v == "TRUE" || v == "1"; }

}  // namespace

ParsedHeader parseMetaImageHeader(const std::string& path, const std::uint8_t* file, std::size_t size) {
  std::map<std::string, std::string> fields;
  std::size_t pos = 0, dataStart = 0;
  bool sawDataFile = false;
  int lines = 0;
  while (pos < size && !sawDataFile) {
    std::size_t end = pos;
    while (end < size && file[end] != '\n') ++end;
    if (end - pos > 4096) throw VolumeError(path, "header line longer than 4096 bytes: not a MetaImage header");
    if (++lines > 1000) throw VolumeError(path, "more than 1000 header lines: not a MetaImage header");
    std::string line = trim(std::string(reinterpret_cast<const char*>(file) + pos, end - pos));
    pos = end < size ? end + 1 : end;
    if (line.empty()) continue;
    std::size_t eq = line.find('=');
    if (eq == std::string::npos) throw VolumeError(path, "not a MetaImage header: a line without '=': '" + line.substr(0, 60) + "'");
    std::string key = trim(line.substr(0, eq)), value = trim(line.substr(eq + 1));
    fields[key] = value;
    if (key == "ElementDataFile") {
      sawDataFile = true;
      dataStart = pos;
    }
  }
  if (!sawDataFile) throw VolumeError(path, "no ElementDataFile line: not a MetaImage header");
  auto need = [&](const std::string& key) {
    auto it = fields.find(key);
    if (it == fields.end()) throw VolumeError(path, "missing " + key);
    return it->second;
  };
  ParsedHeader out;
  VolumeHeader& h = out.header;
  h.format = "MetaImage";
  const std::vector<double> ndims = numbers(need("NDims"), "NDims", path);
  if (ndims.size() != 1 || (ndims[0] != 2 && ndims[0] != 3)) throw VolumeError(path, "NDims must be 2 or 3");
  const int n = int(ndims[0]);
  std::vector<double> dimSize = numbers(need("DimSize"), "DimSize", path);
  if (int(dimSize.size()) != n) throw VolumeError(path, "DimSize needs " + std::to_string(n) + " values");
  for (int a = 0; a < n; ++a) {
    if (!(dimSize[a] >= 1 && dimSize[a] <= double(1 << 20)) || dimSize[a] != std::floor(dimSize[a]))
      throw VolumeError(path, "DimSize values must be whole numbers in 1..1048576");
    h.dims[a] = int(dimSize[a]);
  }
  if (n == 2) h.dims.z = 1;
  std::string spacingKey = fields.count("ElementSpacing") ? "ElementSpacing" : fields.count("ElementSize") ? "ElementSize" : "";
  if (!spacingKey.empty()) {
    std::vector<double> s = numbers(fields[spacingKey], spacingKey, path);
    if (int(s.size()) != n) throw VolumeError(path, spacingKey + " needs " + std::to_string(n) + " values");
    for (int a = 0; a < n; ++a) {
      if (!(s[a] > 0)) throw VolumeError(path, spacingKey + " values must be positive");
      h.spacing[a] = s[a];
    }
  }
  // ITK's convention: MetaImage positions and directions are LPS; turned into RAS here.
  const glm::dvec3 toRas(-1, -1, 1);
  h.space = "RAS";
  for (const char* key : {"Offset", "Position", "Origin"})
    if (fields.count(key)) {
      std::vector<double> o = numbers(fields[key], key, path);
      if (int(o.size()) != n) throw VolumeError(path, std::string(key) + " needs " + std::to_string(n) + " values");
      for (int a = 0; a < n; ++a) h.origin[a] = o[a];
      break;
    }
  h.origin *= toRas;
  for (const char* key : {"TransformMatrix", "Rotation", "Orientation"})
    if (fields.count(key)) {
      std::vector<double> m = numbers(fields[key], key, path);
      if (int(m.size()) != n * n) throw VolumeError(path, std::string(key) + " needs " + std::to_string(n * n) + " values");
      glm::dmat3 dirs(1.0);
      for (int a = 0; a < n; ++a) {
        glm::dvec3 col(0.0);
        for (int b = 0; b < n; ++b) col[b] = m[std::size_t(a * n + b)];  // axis a's direction (ITK's MetaImageIO)
        const double len = glm::length(col);
        if (!(len > 0)) throw VolumeError(path, std::string(key) + ": axis " + std::to_string(a) + " has no direction");
        dirs[a] = col / len;
      }
      h.orientationSource = key;
      h.directions = dirs;
      break;
    }
  for (int a = 0; a < 3; ++a) h.directions[a] *= toRas;
  if (fields.count("ElementNumberOfChannels") && trim(fields["ElementNumberOfChannels"]) != "1")
    throw VolumeError(path, "only one channel per voxel is supported");
  out.type = elementType(need("ElementType"), path);
  h.sampleType = sampleTypeName(out.type);
  out.bigEndian = isTrue(fields.count("ElementByteOrderMSB") ? fields["ElementByteOrderMSB"] : fields["BinaryDataByteOrderMSB"]);
  const bool compressed = fields.count("CompressedData") && isTrue(fields["CompressedData"]);
  h.encoding = compressed ? "zlib" : "raw";
  out.sampleBytes = checkedSampleBytes(path, std::uint64_t(h.dims.x), std::uint64_t(h.dims.y), std::uint64_t(h.dims.z),
                                       sampleSize(out.type));
  DataPart part;
  part.path = path;
  part.gzip = compressed;
  part.length = out.sampleBytes;
  const std::string dataFile = need("ElementDataFile");
  if (dataFile == "LOCAL") {
    part.offset = dataStart;
  } else {
    if (dataFile.find(' ') != std::string::npos || dataFile.rfind("LIST", 0) == 0)
      throw VolumeError(path, "ElementDataFile lists and patterns are not supported: '" + dataFile + "'");
    std::filesystem::path p = std::filesystem::path(dataFile).is_absolute() ? std::filesystem::path(dataFile)
                                                                            : std::filesystem::path(path).parent_path() / dataFile;
    part.path = p.string();
    part.owner = path;
    part.role = "its ElementDataFile '" + dataFile + "'";
    // HeaderSize (a raw file with a preamble) skips bytes; -1 means "the data is at the end".
    if (fields.count("HeaderSize")) {
      std::vector<double> hs = numbers(fields["HeaderSize"], "HeaderSize", path);
      if (hs.size() != 1 || hs[0] != std::floor(hs[0]) || hs[0] < -1 || hs[0] > 1e15)
        throw VolumeError(path, "HeaderSize must be -1 or a byte count");
      if (hs[0] < 0) {
        if (compressed) throw VolumeError(path, "HeaderSize -1 cannot locate compressed data");
        part.fromEnd = true;
      } else {
        part.offset = std::uint64_t(hs[0]);
      }
    }
  }
  out.parts.push_back(part);
  return out;
}

OpenedVolume openMetaImage(const std::string& path) {
  std::vector<std::uint8_t> prefix = readFilePrefix(path, 1 << 20);
  return openParsed(parseMetaImageHeader(path, prefix.data(), prefix.size()));
}

}  // namespace isopoint
