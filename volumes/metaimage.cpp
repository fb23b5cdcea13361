// MetaImage (ITK): `.mha` (header and data in one file, ElementDataFile = LOCAL) and `.mhd` with a
// separate data file. A text header of `Key = Value` lines; the last one is ElementDataFile.
#include <cmath>
#include <filesystem>
#include <map>
#include <sstream>

#include "volumes/load.h"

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

Grid readMetaImage(const std::string& path) {
  std::vector<std::uint8_t> file = readFileBytes(path);
  std::map<std::string, std::string> fields;
  std::size_t pos = 0, dataStart = 0;
  bool sawDataFile = false;
  while (pos < file.size() && !sawDataFile) {
    std::size_t end = pos;
    while (end < file.size() && file[end] != '\n') ++end;
    if (end - pos > 4096) throw VolumeError(path, "header line longer than 4096 bytes: not a MetaImage header");
    std::string line = trim(std::string(file.begin() + long(pos), file.begin() + long(end)));
    pos = end < file.size() ? end + 1 : end;
    if (line.empty()) continue;
    std::size_t eq = line.find('=');
    if (eq == std::string::npos) throw VolumeError(path, "header line without '=': '" + line.substr(0, 60) + "'");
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
  const std::vector<double> ndims = numbers(need("NDims"), "NDims", path);
  if (ndims.size() != 1 || (ndims[0] != 2 && ndims[0] != 3)) throw VolumeError(path, "NDims must be 2 or 3");
  const int n = int(ndims[0]);
  std::vector<double> dimSize = numbers(need("DimSize"), "DimSize", path);
  if (int(dimSize.size()) != n) throw VolumeError(path, "DimSize needs " + std::to_string(n) + " values");
  glm::ivec3 dims(1);
  for (int a = 0; a < n; ++a) {
    if (!(dimSize[a] >= 1 && dimSize[a] <= 1e6) || dimSize[a] != std::floor(dimSize[a]))
      throw VolumeError(path, "DimSize values must be whole numbers in 1..1000000");
    dims[a] = int(dimSize[a]);
  }
  glm::dvec3 spacing(1.0);
  std::string spacingKey = fields.count("ElementSpacing") ? "ElementSpacing" : fields.count("ElementSize") ? "ElementSize" : "";
  if (!spacingKey.empty()) {
    std::vector<double> s = numbers(fields[spacingKey], spacingKey, path);
    if (int(s.size()) != n) throw VolumeError(path, spacingKey + " needs " + std::to_string(n) + " values");
    for (int a = 0; a < n; ++a) {
      if (!(s[a] > 0)) throw VolumeError(path, spacingKey + " values must be positive");
      spacing[a] = s[a];
    }
  }
  glm::dvec3 origin(0.0);
  for (const char* key : {"Offset", "Position", "Origin"})
    if (fields.count(key)) {
      std::vector<double> o = numbers(fields[key], key, path);
      if (int(o.size()) != n) throw VolumeError(path, std::string(key) + " needs " + std::to_string(n) + " values");
      for (int a = 0; a < n; ++a) origin[a] = o[a];
      break;
    }
  if (fields.count("ElementNumberOfChannels") && trim(fields["ElementNumberOfChannels"]) != "1")
    throw VolumeError(path, "only one channel per voxel is supported");
  const SampleType type = elementType(need("ElementType"), path);
  const bool big = isTrue(fields.count("ElementByteOrderMSB") ? fields["ElementByteOrderMSB"] : fields["BinaryDataByteOrderMSB"]);
  const bool compressed = fields.count("CompressedData") && isTrue(fields["CompressedData"]);
  std::vector<std::uint8_t> data;
  std::string dataPath = path;
  const std::string dataFile = need("ElementDataFile");
  if (dataFile == "LOCAL") {
    data.assign(file.begin() + long(dataStart), file.end());
  } else {
    if (dataFile.find(' ') != std::string::npos || dataFile.rfind("LIST", 0) == 0)
      throw VolumeError(path, "ElementDataFile lists and patterns are not supported: '" + dataFile + "'");
    std::filesystem::path p = std::filesystem::path(dataFile).is_absolute() ? std::filesystem::path(dataFile)
                                                                            : std::filesystem::path(path).parent_path() / dataFile;
    dataPath = p.string();
    data = readFileBytes(dataPath);
  }
  if (compressed) data = gunzip(data, dataPath);
  const std::uint64_t count = std::uint64_t(dims.x) * std::uint64_t(dims.y) * std::uint64_t(dims.z);
  const std::uint64_t bytes = count * sampleSize(type);  // dims <= 1e6 each: below 2^63
  if (data.size() < bytes)
    throw VolumeError(dataPath, "truncated: DimSize " + std::to_string(dims.x) + " " + std::to_string(dims.y) + " " +
                                    std::to_string(dims.z) + " needs " + std::to_string(bytes) + " bytes, the data has " +
                                    std::to_string(data.size()));
  Grid g;
  g.dims = dims;
  g.spacing = spacing;
  g.origin = origin;
  // HeaderSize (a raw file with a preamble) skips bytes; -1 means "the data is at the end".
  std::size_t skip = 0;
  if (fields.count("HeaderSize") && dataFile != "LOCAL") {
    double hs = numbers(fields["HeaderSize"], "HeaderSize", path).at(0);
    skip = hs < 0 ? data.size() - std::size_t(bytes) : std::size_t(hs);
    if (skip > data.size() - bytes) throw VolumeError(dataPath, "HeaderSize leaves too few bytes for the data");
  }
  g.values = decodeSamples(data.data() + skip, std::size_t(count), type, big);
  auto [lo, hi] = finiteRange(g.values);
  g.nominalMin = lo;
  g.nominalMax = hi;
  return g;
}

}  // namespace isopoint
