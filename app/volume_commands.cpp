#include "app/volume_commands.h"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <stdexcept>

#include "app/render_command.h"
#include "app/slim_command.h"
#include "core/atomic_file.h"
#include "volumes/formats.h"
#include "volumes/patch_files.h"
#include "volumes/points.h"
#include "volumes/slim_file.h"

namespace isopoint {

namespace {

std::string num(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}

std::string vec3(const glm::dvec3& v) { return "(" + num(v.x + 0.0) + ", " + num(v.y + 0.0) + ", " + num(v.z + 0.0) + ")"; }  // + 0.0: no "-0"

std::string dimsText(const glm::ivec3& d) {
  return std::to_string(d.x) + " x " + std::to_string(d.y) + " x " + std::to_string(d.z);
}

}  // namespace

std::string textHistogram(const Grid& grid, int bins, int width) {
  auto [lo, hi] = finiteRange(grid.values);
  std::vector<std::size_t> counts(std::size_t(std::max(bins, 1)), 0);
  for (float v : grid.values) {
    if (!std::isfinite(v)) continue;
    int b = hi > lo ? int((v - lo) / (hi - lo) * bins) : 0;
    ++counts[std::size_t(std::clamp(b, 0, bins - 1))];
  }
  std::size_t most = 1;
  for (std::size_t c : counts) most = std::max(most, c);
  std::string out;
  for (int b = 0; b < bins; ++b) {
    const double from = lo + (hi - lo) * b / bins;
    // log scale: CT and MR histograms span decades (air dominates)
    const int bar = counts[std::size_t(b)] ? 1 + int(std::lround((width - 1) * std::log1p(double(counts[std::size_t(b)])) /
                                                                  std::log1p(double(most))))
                                           : 0;
    char line[160];
    std::snprintf(line, sizeof line, "  %12s  %12zu  ", num(from).c_str(), counts[std::size_t(b)]);
    out += line + std::string(std::size_t(bar), '#') + "\n";
  }
  return out;
}

namespace {

// `info` on a point file or synthetic-points spec: the header, then the points' bounds, spacing
// and values.
int runPointInfo(const InfoSettings& s, std::ostream& out) {
  RenderSettings defaults;
  PointLoadOptions options;
  options.maxMemory = s.load.maxMemory;
  options.bytesPerPoint = renderBytesPerPoint(defaults);
  PointFileInfo info = inspectPoints(s.input, options);
  out << "input        " << s.input << "\n";
  out << "format       " << info.format << "\n";
  out << "points       " << info.count << "\n";
  std::string props;
  for (const std::string& p : info.properties) props += (props.empty() ? "" : ", ") + p;
  out << "properties   " << (props.empty() ? std::string("(generated)") : props) << "\n";
  const std::uint64_t budget = s.load.maxMemory ? s.load.maxMemory : defaultMemoryBudget();
  out << "memory       render " << formatBytes(double(info.count) * options.bytesPerPoint) << "; budget "
      << formatBytes(double(budget)) << "\n";
  PointCloud cloud = loadPoints(s.input, options, &info);
  out << "normals      " << (cloud.hasNormals() ? "yes" : "no") << "\n";
  for (const std::string& n : info.notes) out << "note         " << n << "\n";
  Bounds b = cloud.bounds();
  out << "bounds       " << vec3(b.lo) << " to " << vec3(b.hi) << " mm\n";
  out << "spacing      " << num(meanPointSpacing(cloud)) << " mm (mean distance to the 6 nearest points)\n";
  if (cloud.hasValues()) {
    auto [lo, hi] = finiteRange(cloud.values);
    out << "values       " << cloud.valueName << ": min " << num(lo) << "  max " << num(hi) << "\n";
  }
  return 0;
}

}  // namespace

static int runPatchInfo(const InfoSettings& s, std::ostream& out) {
  PatchFileInfo info;
  const PatchSet set = loadPatches(s.input, s.load.maxMemory, &info);
  out << "input        " << s.input << "\n";
  out << "format       " << info.format << "\n";
  out << "patches      " << set.patches.size() << " (degree up to " << info.maxDegreeU << " x " << info.maxDegreeV << ", "
      << set.controlPointCount() << " control points)\n";
  const Bounds b = Scene::patches(set).bounds();
  out << "bounds       " << vec3(b.lo) << " to " << vec3(b.hi) << "\n";
  out << "orientation  " << (info.turnedOutward ? "turned over so that the normals face out" : "normals face out as given") << "\n";
  for (const std::string& n : info.notes) out << "note         " << n << "\n";
  return 0;
}

int runInfo(const InfoSettings& s, std::ostream& out) {
  if (isPointInput(s.input)) return runPointInfo(s, out);
  if (isPatchInput(s.input)) return runPatchInfo(s, out);
  if (isSlimInput(s.input)) return runSlimInfo(s.input, s.load.maxMemory, out);
  OpenedVolume v = openVolume(s.input, s.load);
  const VolumeHeader& h = v.header;
  out << "input        " << s.input << "\n";
  out << "format       " << h.format << " (" << h.encoding << ")\n";
  const double voxels = double(h.dims.x) * h.dims.y * h.dims.z;
  out << "dims         " << dimsText(h.dims) << "  (" << num(voxels / 1e6) << " M voxels)\n";
  out << "type         " << h.sampleType;
  if (h.slope != 1.0 || h.intercept != 0.0) out << ", scaled: value = " << num(h.slope) << " * stored + " << num(h.intercept);
  out << "\n";
  out << "spacing      " << num(h.spacing.x) << " x " << num(h.spacing.y) << " x " << num(h.spacing.z) << " mm\n";
  out << "origin       " << vec3(h.origin) << " mm" << (h.space.empty() ? "" : " (" + h.space + ")") << "\n";
  const std::string code = orientationCode(h.directions, h.space);
  out << "orientation  " << (code.empty() ? std::string("no patient space") : code) << " (" << h.orientationSource << ")" << "\n";
  out << "directions   i " << vec3(h.directions[0]) << "  j " << vec3(h.directions[1]) << "  k " << vec3(h.directions[2]) << "\n";
  out << "rendered     in index order with the physical spacing (directions are reported and kept by convert, not applied)\n";
  for (const std::string& n : h.notes) out << "note         " << n << "\n";

  RenderSettings defaults;
  const double renderPerVoxel = renderBytesPerVoxel(defaults);
  glm::ivec3 kept;
  try {
    kept = sampledDims(h.dims, s.load.sampling);
  } catch (const std::invalid_argument& e) {
    throw VolumeError(s.input, e.what());
  }
  const double keptVoxels = double(kept.x) * kept.y * kept.z;
  const std::uint64_t budget = s.load.maxMemory ? s.load.maxMemory : defaultMemoryBudget();
  if (s.load.sampling.crop || s.load.sampling.downsample > 1) out << "kept         " << dimsText(kept) << " (after --crop / --downsample)\n";
  out << "memory       grid " << formatBytes(keptVoxels * 4) << "; render (pss, " << gpu::precisionName(defaults.precision) << " texture) "
      << formatBytes(keptVoxels * renderPerVoxel + double(readingBytes(h.dims, s.load.sampling)) + double(h.readerBytes))
      << " + 12 B a voxel near the surface (gradient); budget " << formatBytes(double(budget)) << "\n";
  LoadOptions load = s.load;
  load.bytesPerVoxel = 4.0;
  Grid g = loadVolume(s.input, load);  // a failure goes to stderr with exit 1, after the header above
  auto [lo, hi] = finiteRange(g.values);
  double sum = 0;
  std::size_t finite = 0;
  for (float x : g.values)
    if (std::isfinite(x)) sum += x, ++finite;
  out << "values       min " << num(lo) << "  max " << num(hi) << "  mean " << num(finite ? sum / double(finite) : 0.0);
  if (finite != g.values.size()) out << "  (" << g.values.size() - finite << " NaN/Inf)";
  out << "\n";
  out << "default iso  " << num(defaultIso(g)) << (g.suggestedIso ? " (the input's suggestion)" : " (Otsu's threshold)") << "\n";
  out << "histogram    (16 bins from min to max, bars on a log scale)\n" << textHistogram(g, 16, 40);
  return 0;
}

int runConvert(const ConvertSettings& s, std::ostream& out) {
  requireWritableTarget(s.output);
  if (writableFormatOf(s.output).empty())
    throw std::invalid_argument(s.output + ": cannot write this format (by extension: .nrrd, .nii, .nii.gz, .vdb)");
  std::error_code ec;
  if (std::filesystem::exists(s.output, ec) && std::filesystem::equivalent(s.input, s.output, ec))
    throw std::invalid_argument(s.output + ": is the input; convert never writes onto its input");
  LoadOptions load = s.load;
  load.bytesPerVoxel = writableFormatOf(s.output) == "VDB" ? 12.0 : 4.0;  // the VDB tree holds a second copy
  Grid g = loadVolume(s.input, load);
  writeVolume(g, s.output, s.write);
  out << s.input << " -> " << s.output << ": " << dimsText(g.dims) << " voxels, spacing " << num(g.spacing.x) << " x "
      << num(g.spacing.y) << " x " << num(g.spacing.z) << " mm, origin " << vec3(g.origin) << "\n";
  return 0;
}

}  // namespace isopoint
