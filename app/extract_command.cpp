#include "app/extract_command.h"

#include <cctype>
#include <chrono>

#include "app/method_registry.h"
#include "core/atomic_file.h"
#include "core/cell_fits.h"
#include "core/slim_sampler.h"
#include "volumes/mesh.h"
#include "volumes/points.h"
#include "volumes/scenes.h"
#include "volumes/writers.h"

namespace isopoint {

namespace {

// The volume's trilinear value at each point (what the PLY's value property holds).
void attachValues(PointCloud& cloud, const Grid& grid) {
  cloud.values.resize(cloud.size());
  for (std::size_t i = 0; i < cloud.size(); ++i) cloud.values[i] = float(grid.trilinear(glm::dvec3(cloud.positions[i])));
  cloud.valueName = "value";
}

// Marching-cubes vertices with the Sobel gradient's direction, turned towards lower values as the
// PSS samples are (core/slim_sampler.h).
PointCloud meshVertices(const PreparedVolume& v) {
  const Grid& g = v.grid;
  const TriangleMesh mesh = extractIsoMesh(g, v.surface.iso);
  PointCloud cloud;
  cloud.positions.reserve(mesh.positions.size());
  cloud.normals.reserve(mesh.positions.size());
  for (const glm::vec3& p : mesh.positions) {
    const glm::dvec3 idx = glm::clamp(g.toIndex(glm::dvec3(p)), glm::dvec3(0.0), glm::dvec3(g.dims - 1));
    glm::dvec3 grad(0.0);
    for (int a = 0; a < 3; ++a)
      grad[a] = trilinearAt(g.dims, idx, [&](int i, int j, int k) { return double(v.gradient.at(i, j, k)[a]); });
    const double len = glm::length(grad);
    if (!(len > 0.0) || !std::isfinite(len)) continue;  // a flat spot: no direction to give
    cloud.positions.push_back(p);
    cloud.normals.push_back(glm::vec3(-grad / len));
  }
  cloud.truth = g.truth;
  return cloud;
}

}  // namespace

PointCloud extractSurfacePoints(const ExtractSettings& s, std::ostream& notes) {
  RenderSettings r = s.render;
  r.method = "pss";
  if (s.fromMesh && r.gradientThreshold) throw UsageError("--from-mesh extracts iso-surfaces (not --gradient)");
  if (isPointInput(r.input)) throw UsageError(r.input + ": extract reads volumes (this is a point cloud already)");
  LoadOptions load = r.load;
  load.bytesPerVoxel = renderBytesPerVoxel(r);
  RenderRun run;
  std::unique_ptr<PreparedScene> prepared = prepareScene(loadScene(r.input, load, renderBytesPerPoint(r)), r, run);
  for (const std::string& n : run.notes) notes << r.input << ": " << n << "\n";
  if (prepared->kind != SceneKind::Volume) throw UsageError(r.input + ": extract reads volumes");
  const PreparedVolume& v = *prepared->volume;
  if (!(v.maxGradient > 0.0)) throw VolumeError(r.input, "is constant: it holds no surface to extract");
  PointCloud cloud;
  if (s.fromMesh) {
    cloud = meshVertices(v);
  } else {
    PssParams params = run.pss;  // the window resolved from the noise, as render does
    params.scheme = PssScheme::Cells;
    const PssVolume fitVolume = v.fitVolume();
    const CellFitTable table = buildCellFits(fitVolume, params);
    cloud = orientedSamples(table, fitVolume);
    notes << r.input << ": " << table.crossingCells << " surface cells, " << table.fitted << " projected onto the PSS\n";
  }
  if (s.spacing > 0.0) cloud = thinPoints(cloud, s.spacing);
  attachValues(cloud, v.grid);
  return cloud;
}

int runExtract(const ExtractSettings& s, std::ostream& out) {
  if (s.output.empty()) throw UsageError("extract: give the points' file with -o points.ply");
  std::string ext = s.output.size() >= 4 ? s.output.substr(s.output.size() - 4) : "";
  for (char& c : ext) c = char(std::tolower(static_cast<unsigned char>(c)));
  if (ext != ".ply") throw UsageError(s.output + ": extract writes PLY (the output must end in .ply)");
  requireWritableTarget(s.output);
  const auto t0 = std::chrono::steady_clock::now();
  const PointCloud cloud = extractSurfacePoints(s, out);
  if (cloud.size() == 0) throw VolumeError(s.render.input, "no surface points at this iso-value or threshold: nothing written");
  writePointsPly(cloud, s.output);
  const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  out << s.render.input << " -> " << s.output << ": " << cloud.size() << " oriented points ("
      << (s.fromMesh ? "marching-cubes vertices" : "PSS samples") << ") in " << ms << " ms\n";
  return 0;
}

}  // namespace isopoint
