#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>

#include "volumes/formats.h"
#include "volumes/input_file.h"

namespace isopoint {

namespace {
bool endsWith(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() && std::equal(suffix.rbegin(), suffix.rend(), s.rbegin(),
                                                 [](char a, char b) { return std::tolower(a) == std::tolower(b); });
}
bool isSynthetic(const std::string& input) { return input.rfind("synthetic:", 0) == 0; }
}  // namespace

std::uint64_t defaultMemoryBudget() {
  const long pages = sysconf(_SC_PHYS_PAGES), pageSize = sysconf(_SC_PAGESIZE);
  if (pages <= 0 || pageSize <= 0) return std::uint64_t(4) << 30;
  return std::uint64_t(pages) * std::uint64_t(pageSize) / 2;
}

std::uint64_t parseMemorySize(const std::string& text) {
  char* end = nullptr;
  const double v = std::strtod(text.c_str(), &end);
  if (text.empty() || end == text.c_str() || !std::isfinite(v) || !(v > 0))
    throw std::invalid_argument("--max-memory: '" + text + "' is not a size (e.g. 512M, 4G)");
  std::string unit(end);
  if (!unit.empty() && (unit.back() == 'B' || unit.back() == 'b')) unit.pop_back();
  if (unit.size() == 2 && (unit[1] == 'i' || unit[1] == 'I')) unit.pop_back();  // "GiB"
  double scale = 1;
  if (unit.empty()) scale = 1;
  else if (unit == "K" || unit == "k") scale = 1024.0;
  else if (unit == "M" || unit == "m") scale = 1024.0 * 1024;
  else if (unit == "G" || unit == "g") scale = 1024.0 * 1024 * 1024;
  else if (unit == "T" || unit == "t") scale = 1024.0 * 1024 * 1024 * 1024;
  else throw std::invalid_argument("--max-memory: unknown unit in '" + text + "' (K, M, G or T)");
  const double bytes = v * scale;
  if (bytes > 1.8e19) throw std::invalid_argument("--max-memory: '" + text + "' is too large");
  return std::uint64_t(bytes);
}

std::string formatBytes(double bytes) {
  const char* units[] = {"bytes", "KiB", "MiB", "GiB", "TiB", "PiB", "EiB"};
  int u = 0;
  while (bytes >= 1024 && u < 6) bytes /= 1024, ++u;
  char buf[64];
  std::snprintf(buf, sizeof buf, u == 0 ? "%.0f %s" : "%.1f %s", bytes, units[u]);
  return buf;
}

std::string orientationCode(const glm::dmat3& directions, const std::string& space) {
  if (space != "RAS") return "";
  std::string code;
  for (int a = 0; a < 3; ++a) {
    const glm::dvec3 d = directions[a];
    int best = 0;
    for (int c = 1; c < 3; ++c)
      if (std::abs(d[c]) > std::abs(d[best])) best = c;
    if (std::abs(d[best]) < 0.9998) return "oblique";
    static const char pos[] = {'R', 'A', 'S'}, neg[] = {'L', 'P', 'I'};
    code += d[best] > 0 ? pos[best] : neg[best];
  }
  return code;
}

std::string formatOf(const std::string& input) {
  if (isSynthetic(input)) return "synthetic";
  std::error_code ec;
  if (std::filesystem::is_directory(input, ec)) return "DICOM";
  if (endsWith(input, ".nrrd") || endsWith(input, ".nhdr")) return "NRRD";
  if (endsWith(input, ".nii") || endsWith(input, ".nii.gz") || endsWith(input, ".hdr") || endsWith(input, ".hdr.gz")) return "NIfTI";
  if (endsWith(input, ".mha") || endsWith(input, ".mhd")) return "MetaImage";
  if (endsWith(input, ".vdb")) return "VDB";
  if (endsWith(input, ".dcm")) return "DICOM file";
  return "raw";
}

OpenedVolume openVolume(const std::string& input, const LoadOptions& options) {
  try {
    if (isSynthetic(input)) {
      (void)syntheticDims(input);  // checks the spec before anything is generated
      return openSynthetic(input);
    }
    std::error_code ec;
    if (!std::filesystem::is_directory(input, ec)) (void)requireRegularFile(input);
    const std::string format = formatOf(input);
    const std::uint64_t budget = options.maxMemory ? options.maxMemory : defaultMemoryBudget();
    OpenedVolume v;
    if (format == "DICOM") v = openDicom(input, options.series, budget);
    else if (format == "DICOM file") v = openDicom(std::filesystem::path(input).parent_path().string(), options.series, budget);
    else if (format == "NRRD") v = openNrrd(input);
    else if (format == "NIfTI") v = openNifti(input);
    else if (format == "MetaImage") v = openMetaImage(input);
    else if (format == "VDB") v = openVdb(input, options.gridName, budget);
    else v = openRaw(input, options);
    if (options.spacing) v.header.spacing = *options.spacing;
    return v;
  } catch (const VolumeError& e) {
    if (std::string(e.what()).rfind(input, 0) == 0) throw;
    throw VolumeError(input, e.what());  // a data file of a header: name both
  } catch (const std::bad_alloc&) {
    throw VolumeError(input, "not enough memory to read its header");
  } catch (const std::exception& e) {
    throw VolumeError(input, e.what());
  }
}

namespace {

std::uint64_t neededBytes(const VolumeHeader& h, const Sampling& sampling, double bytesPerVoxel) {
  const glm::ivec3 d = sampledDims(h.dims, sampling);
  const double voxels = double(d.x) * double(d.y) * double(d.z);
  return std::uint64_t(std::min(1.8e19, voxels * bytesPerVoxel + double(readingBytes(h.dims, sampling)) + double(h.readerBytes)));
}

void checkBudget(const std::string& input, const VolumeHeader& h, const LoadOptions& o) {
  const std::uint64_t budget = o.maxMemory ? o.maxMemory : defaultMemoryBudget();
  const std::uint64_t need = neededBytes(h, o.sampling, o.bytesPerVoxel);
  if (need <= budget) return;
  const glm::ivec3 d = sampledDims(h.dims, o.sampling);
  std::string msg = "needs " + formatBytes(double(need)) + " (" + std::to_string(d.x) + "x" + std::to_string(d.y) + "x" +
                    std::to_string(d.z) + " voxels at " + std::to_string(int(std::lround(o.bytesPerVoxel))) +
                    " bytes each for the grid and what is built from it), more than the memory budget of " +
                    formatBytes(double(budget)) + " (--max-memory)";
  for (int n = std::max(2, o.sampling.downsample * 2); n <= 64; n *= 2) {
    Sampling s = o.sampling;
    s.downsample = n;
    const std::uint64_t fit = neededBytes(h, s, o.bytesPerVoxel);
    if (fit <= budget) {
      msg += "; try --downsample " + std::to_string(n) + " (needs " + formatBytes(double(fit)) + ") or --crop x0,y0,z0,x1,y1,z1";
      throw VolumeError(input, msg);
    }
  }
  throw VolumeError(input, msg + "; try --crop x0,y0,z0,x1,y1,z1 and --downsample N, or a larger --max-memory");
}

}  // namespace

Grid loadVolume(const std::string& input, const LoadOptions& options) {
  Grid g;
  try {
    if (options.sampling.downsample < 1 || options.sampling.downsample > 64)
      throw VolumeError(input, "--downsample must lie in 1..64");
    if (isSynthetic(input)) {  // generated in full: check the budget on its spec first
      VolumeHeader spec;
      spec.dims = syntheticDims(input);
      spec.readerBytes = std::uint64_t(spec.dims.x) * std::uint64_t(spec.dims.y) * std::uint64_t(spec.dims.z) * 4;
      (void)cropBox(spec.dims, options.sampling);
      checkBudget(input, spec, options);
    }
    OpenedVolume v = openVolume(input, options);
    (void)cropBox(v.header.dims, options.sampling);  // a crop outside the grid is refused first
    checkBudget(input, v.header, options);
    g = assembleGrid(v, options.sampling);
    validateGrid(g);
  } catch (const VolumeError& e) {
    if (std::string(e.what()).rfind(input, 0) == 0) throw;
    throw VolumeError(input, e.what());
  } catch (const std::bad_alloc&) {
    throw VolumeError(input, "not enough memory for this volume (try --downsample N or --crop)");
  } catch (const std::exception& e) {
    throw VolumeError(input, e.what());
  }
  return g;
}

}  // namespace isopoint
