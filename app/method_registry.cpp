#include "app/method_registry.h"

#include "core/slim_lod.h"

#include <algorithm>
#include <chrono>

#include "app/render_command.h"
#include "core/cell_fits.h"
#include "core/normal_estimation.h"
#include "core/patch_sampling.h"
#include "core/point_pss.h"
#include "core/shading.h"
#include "core/raycast.h"
#include "core/slim_render.h"
#include "core/slim_sampler.h"
#include "core/ray_extract.h"
#include "gpu/mesh_method.h"
#include "gpu/point_pss_method.h"
#include "gpu/point_pss_passes.h"
#include "gpu/point_splat_method.h"
#include "gpu/pss_cell_method.h"
#include "gpu/pss_slice_method.h"
#include "gpu/raycast_method.h"
#include "gpu/slim_method.h"
#include "gpu/spline_method.h"
#include "volumes/mesh.h"

namespace isopoint {

namespace {

std::vector<std::string> pssCounterNames() {
  std::vector<std::string> names;
  for (const auto& [name, value] : ExtractStats{}.named()) names.push_back(name);
  // The cell scheme's (core/cell_fits.h): crossing cells, those with a fit kept, those whose
  // projection landed away from the cell; its outcomes and events share the names above.
  for (const char* n : {"cells", "cell_fits", "cells_away"}) names.emplace_back(n);
  names.push_back("fallback");  // pixels given the trilinear crossing (counted on the image)
  names.push_back("blended");   // pixels the PSS drew (counted on the image)
  // The PSS of a point cloud (core/point_pss.h): the points with and without an initial quadric,
  // and on the CPU the rays by outcome (kernel::POINT_*).
  for (const char* n : {"point_fits", "points_unfitted", "rays_converged", "rays_unsettled", "rays_initial", "rays_missed",
                        "rays_budget", "shadowed", "reflected"})
    names.emplace_back(n);
  return names;
}

// The point PSS model of a cloud, its build timed as the "build" stage.
PointPssModel timedPointPss(const PreparedScene& p, const RenderSettings& s, RenderRun& run) {
  auto t0 = std::chrono::steady_clock::now();
  PointPssModel model;
  try {
    model = buildPointPss(*p.cloud, pointPssParams(*p.cloud, s.pointH, s.pointIterations));
  } catch (const std::invalid_argument& e) {
    throw std::runtime_error(s.input + ": no point set surface: " + e.what());
  }
  run.timingsMs["build"] = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  run.pointModelBytes = model.bytes();
  run.pointModelPoints = p.cloud->size();
  if (model.unfitted > 0)
    run.notes.push_back(s.input + ": " + std::to_string(model.unfitted) + " of " + std::to_string(p.cloud->size()) +
                        " points have fewer than " + std::to_string(kernel::POINT_MIN_NEIGHBOURS) +
                        " neighbours within 2h: no quadric there (isolated points; raise --point-h to bridge them)");
  return model;
}

gpu::Counters pointBuildCounters(const PointPssModel& m) {
  return {{"point_fits", m.fitted}, {"points_unfitted", m.unfitted}};
}

gpu::Counters cellCounters(const CellFitTable& t) {
  ExtractStats s;
  s.outcomes = t.outcomes;
  s.events = t.events;
  const auto named = s.named();
  gpu::Counters out = {{"projections", t.crossingCells}};
  // The slice scheme's first six counts (generated ... guard_rejected) mean nothing here.
  out.insert(out.end(), named.begin() + 6, named.end());
  out.emplace_back("cells", t.crossingCells);
  out.emplace_back("cell_fits", t.fitted);
  out.emplace_back("cells_away", t.projectedAway);
  return out;
}

// The view-independent fits of the cell scheme, timed as the "build" stage.
CellFitTable timedCellFits(const PssVolume& volume, const PssParams& params, RenderRun& run) {
  auto t0 = std::chrono::steady_clock::now();
  CellFitTable table = buildCellFits(volume, params);
  run.timingsMs["build"] = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  run.cellFitBytes = table.bytes();
  return table;
}

gpu::Counters toCounters(const ExtractStats& stats) {
  gpu::Counters out;
  for (const auto& [name, value] : stats.named()) out.emplace_back(name, value);
  return out;
}

MethodEntry pssEntry(const std::string& name, PssMethod which, const std::string& summary) {
  MethodEntry e;
  e.name = name;
  e.summary = summary;
  e.kinds = {SceneKind::Volume};
  e.counters = pssCounterNames();
  e.interactive = "predictor";
  e.pssParameters = true;
  e.makeGpu = [which](const PreparedScene& p, const RenderSettings& s, RenderRun& run) -> std::unique_ptr<gpu::SceneMethod> {
    if (p.kind == SceneKind::Points) {
      const PointPssModel model = timedPointPss(p, s, run);
      if (s.pointPasses) {
        if (s.shadows) throw UsageError("--shadows: the grid version traces shadow rays (--point-pss grid), the multi-pass one cannot");
        if (s.reflect) throw UsageError("--reflect: the grid version traces mirror rays (--point-pss grid), the multi-pass one cannot");
        return std::make_unique<gpu::PointPssPassesMethod>(model, pointBuildCounters(model));
      }
      return std::make_unique<gpu::PointPssMethod>(model, pointBuildCounters(model), s.shadows, s.reflect, s.shading);
    }
    PssParams params = run.pss;
    params.method = which;
    const PssVolume volume = p.volume->uploadVolume();
    std::unique_ptr<gpu::SceneMethod> method;
    if (cellSchemeApplies(params, volume)) {
      CellFitTable table = timedCellFits(p.volume->fitVolume(), params, run);
      gpu::Counters counters = cellCounters(table);
      p.volume->releaseDisposableGradients();
      method = std::make_unique<gpu::PssCellMethod>(volume, *p.volume->occupancy, params, std::move(table), std::move(counters),
                                                    s.precision);
    } else {
      p.volume->releaseDisposableGradients();
      method = std::make_unique<gpu::PssSliceMethod>(volume, *p.volume->occupancy, params, s.precision);
    }
    p.volume->releaseDisposableValues();
    return method;
  };
  e.runCpu = [which](const PreparedScene& p, const RenderSettings& s, const Camera& camera, RenderRun& run,
                     const ProgressFn& progress) {
    if (p.kind == SceneKind::Points) {
      const PointPssModel model = timedPointPss(p, s, run);
      PointPssStats stats;
      const glm::dvec3 light = s.shadows ? glm::dvec3(lightDirection(s.shading, camera)) : glm::dvec3(0.0);
      HitImage hits = renderPointPssCpu(model, camera, stats, progress, light, s.reflect);
      run.counters = pointBuildCounters(model);
      if (s.shadows) run.counters.emplace_back("shadowed", stats.shadowed);
      if (s.reflect) run.counters.emplace_back("reflected", stats.reflected);
      const char* names[] = {"rays_converged", "rays_unsettled", "rays_initial", "rays_missed", "rays_budget"};
      for (int o = 0; o < kernel::POINT_STATUS_COUNT; ++o) run.counters.emplace_back(names[o], stats.outcomes[std::size_t(o)]);
      run.counted = true;
      return hits;
    }
    PssParams params = run.pss;
    params.method = which;
    const Grid& grid = p.volume->grid;
    if (cellSchemeApplies(params, p.volume->volume())) {
      CellFitTable table = timedCellFits(p.volume->fitVolume(), params, run);
      CellExtractStats stats;
      HitImage hits = extractCellsCpu(p.volume->volume(), params, table, camera, *p.volume->occupancy, stats);
      run.counters = cellCounters(table);
      run.counted = true;
      if (progress) progress(1.0);
      return hits;
    }
    SlicePlan plan = makeSlicePlan(camera, grid, pssConstants(params, grid).b);
    ExtractStats stats;
    HitImage hits = extractCpu(p.volume->volume(), params, camera, *p.volume->occupancy, plan, stats, progress);
    run.counters = toCounters(stats);
    run.counted = true;
    return hits;
  };
  return e;
}

}  // namespace

// What a SLIM is fitted to: a cloud's own oriented points, or a volume's PSS samples (one per
// crossing cell, core/slim_sampler.h).
PointCloud slimInputPoints(const PreparedScene& p, RenderRun& run, const std::string& input) {
  if (p.kind == SceneKind::Points) {
    PointCloud cloud = *p.cloud;
    if (cloud.hasNormals()) return cloud;
    NormalEstimate estimate;
    try {
      estimate = estimateNormals(cloud);
    } catch (const std::invalid_argument& e) {
      throw VolumeError(input, std::string("no normals can be estimated: ") + e.what());
    }
    run.notes.push_back(input + ": normals estimated (PCA over 10 neighbours, oriented over the neighbour graph): " +
                        std::to_string(estimate.unoriented) + " of " + std::to_string(cloud.size()) +
                        " points could not be oriented, " + std::to_string(estimate.components) + " pieces");
    return cloud;
  }
  PssParams params = run.pss;
  params.scheme = PssScheme::Cells;
  const PssVolume volume = p.volume->volume();
  if (!cellSchemeApplies(params, volume)) throw UsageError("--method slim samples iso-surfaces of volumes with a gradient");
  const PssVolume fitVolume = p.volume->fitVolume();
  return orientedSamples(buildCellFits(fitVolume, params), fitVolume);
}

int slimSlabs(const RenderSettings& s, std::size_t points) {
  if (s.slimSlabs > 0) return s.slimSlabs;
  const double budget = double(s.load.maxMemory ? s.load.maxMemory : defaultMemoryBudget());
  return slimSlabsFor(points, budget - double(points) * renderBytesPerPoint(s));
}

SlimModel buildSlimModel(const PreparedScene& p, const RenderSettings& s, RenderRun& run) {
  auto t0 = std::chrono::steady_clock::now();
  const PointCloud points = slimInputPoints(p, run, s.input);
  // A volume's samples are its PSS extraction (isopoint extract's), timed apart so the fit's own
  // throughput can be read beside the whole build's.
  run.timingsMs["build_samples"] = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  SlimModel model;
  SlimFitParams params = s.slim;
  params.slabs = slimSlabs(s, points.size());
  try {
    model = buildSlim(points, params);
  } catch (const std::invalid_argument& e) {
    throw std::runtime_error(s.input + ": no SLIM model: " + e.what());
  }
  run.timingsMs["build"] = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  run.counters = {{"slim_points", points.size()}, {"surfels", model.size()}, {"leaves", model.leafCount()},
                  {"slabs", std::uint64_t(params.slabs)}};
  run.counted = true;
  return model;
}

namespace {

// What the spline pre-sampling holds a sample (see the spline entry), and its cap in samples.
constexpr double kPresampleBytesPerSample = 172.0;
constexpr double kMaxPresamples = 16e6;

// Refuses a tessellation past the memory budget or the 32-bit indices, before it is made.
void checkTessellation(const PatchSet& set, int steps, const RenderSettings& s) {
  const double vertices = double(set.patches.size()) * double(steps + 1) * double(steps + 1);
  const double bytes = vertices * 2 * 24 + double(set.patches.size()) * 2.0 * steps * steps * 12;  // CPU and GPU copies
  const double budget = double(s.load.maxMemory ? s.load.maxMemory : defaultMemoryBudget());
  if (vertices >= 4294967296.0 || bytes > budget)
    throw VolumeError(s.input, "tessellating " + std::to_string(set.patches.size()) + " patches at " + std::to_string(steps) +
                                   " steps needs " + formatBytes(bytes) + ", more than the memory budget of " + formatBytes(budget) +
                                   " (--max-memory, --tessellate-steps)");
}

std::vector<MethodEntry> makeRegistry() {
  std::vector<MethodEntry> r;
  r.push_back(pssEntry("predictor", PssMethod::Predictor, "the weighted-least-squares predictor alone (paper 001, section 5.1)"));
  r.push_back(pssEntry("pss", PssMethod::PredictorCorrector,
                       "point set surface: WLS predictor and MLS corrector (paper 001); of a point cloud, ray traced with MLS projection (section 5.2)"));
  r.back().kinds.push_back(SceneKind::Points);
  {
    MethodEntry e;
    e.name = "raycast";
    e.summary = "baseline: first-hit ray casting of the trilinear volume, refined by bisection";
    e.kinds = {SceneKind::Volume};
    e.isoOnly = true;
    e.makeGpu = [](const PreparedScene& p, const RenderSettings& s, RenderRun&) -> std::unique_ptr<gpu::SceneMethod> {
      p.volume->releaseDisposableGradients();
      auto method = std::make_unique<gpu::RaycastMethod>(p.volume->uploadVolume(), *p.volume->occupancy, s.raycastParams, s.precision);
      p.volume->releaseDisposableValues();
      return method;
    };
    e.runCpu = [](const PreparedScene& p, const RenderSettings& s, const Camera& camera, RenderRun& run, const ProgressFn&) {
      return raycastCpu(p.volume->grid, p.volume->gradient, *p.volume->occupancy, run.surface.iso, s.raycastParams, camera);
    };
    r.push_back(std::move(e));
  }
  {
    MethodEntry e;
    e.name = "mesh";
    e.summary = "baseline: OpenVDB's volumeToMesh triangles drawn by GL";
    e.kinds = {SceneKind::Volume};
    e.isoOnly = true;
    e.makeGpu = [](const PreparedScene& p, const RenderSettings&, RenderRun& run) -> std::unique_ptr<gpu::SceneMethod> {
      // The extraction is the mesh's own stage ("mesh" in timings); "extract" is then its draw.
      auto t0 = std::chrono::steady_clock::now();
      TriangleMesh mesh = extractIsoMesh(p.volume->grid, run.surface.iso);
      run.timingsMs["mesh"] = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
      run.meshTriangles = mesh.triangles.size();
      return std::make_unique<gpu::MeshMethod>(p.volume->volume(), mesh);
    };
    r.push_back(std::move(e));
  }
  {
    MethodEntry e;
    e.name = "points";
    e.summary = "point splats: discs oriented by the normals, blended; round sprites without normals";
    e.kinds = {SceneKind::Points};
    e.counters = {"points"};
    e.makeGpu = [](const PreparedScene& p, const RenderSettings& s, RenderRun&) -> std::unique_ptr<gpu::SceneMethod> {
      double radius = s.pointRadius * (p.pointSpacing > 0 ? p.pointSpacing : 0.01 * glm::length(p.bounds.hi - p.bounds.lo) + 1e-6);
      return std::make_unique<gpu::PointSplatMethod>(*p.cloud, radius);
    };
    r.push_back(std::move(e));
  }
  {
    MethodEntry e;
    e.name = "slim";
    e.summary = "SLIM: sparse low-degree implicit surfels fitted once (paper 002), drawn in its two stages: first hits, then blended";
    e.kinds = {SceneKind::Slim, SceneKind::Points, SceneKind::Volume};
    e.counters = {"slim_points", "surfels", "leaves", "slabs", "drawn", "drawn_points"};
    e.isoOnly = true;
    e.makeGpu = [](const PreparedScene& p, const RenderSettings& s, RenderRun& run) -> std::unique_ptr<gpu::SceneMethod> {
      // A .slim file is drawn as it is; clouds and volumes are fitted first.
      if (p.kind == SceneKind::Slim) {
        run.slimModel = p.slim;
        return std::make_unique<gpu::SlimMethod>(*p.slim, gpu::Counters{{"surfels", p.slim->size()}, {"leaves", p.slim->leafCount()}},
                                                 s.slimLod);
      }
      auto model = std::make_shared<const SlimModel>(buildSlimModel(p, s, run));
      run.slimModel = model;
      return std::make_unique<gpu::SlimMethod>(*model, run.counters, s.slimLod);
    };
    e.runCpu = [](const PreparedScene& p, const RenderSettings& s, const Camera& camera, RenderRun& run,
                  const ProgressFn& progress) {
      // A .slim file is drawn as it is; clouds and volumes are fitted first.
      if (p.kind != SceneKind::Slim) run.slimModel = std::make_shared<const SlimModel>(buildSlimModel(p, s, run));
      else run.slimModel = p.slim, run.counters = {{"surfels", p.slim->size()}, {"leaves", p.slim->leafCount()}}, run.counted = true;
      const SlimModel& model = *run.slimModel;
      const std::vector<int> cut = slimLodCut(model, slimCoverDeviations(model), camera, s.slimLod);  // what the GL method draws
      const std::size_t drawn = cut.size();
      const SlimIndex index(model, cut);
      SlimFrameStats stats;
      HitImage hits = renderSlimCpu(model, index, camera, stats, progress);
      run.counters.emplace_back("drawn", drawn);
      if (stats.hits) run.curvatureMeans = glm::dvec2(stats.meanCurvatureSum, stats.gaussianCurvatureSum) / double(stats.hits);
      return hits;
    };
    r.push_back(std::move(e));
  }
  {
    MethodEntry e;
    e.name = "spline";
    e.summary = "budget sampling of Bezier patches (paper 000): pre-sampled once, a prefix per patch drawn as GL points within --budget";
    e.kinds = {SceneKind::Patches};
    e.counters = {"patches", "samples", "points_drawn", "point_size_min", "point_size_max"};
    e.makeGpu = [](const PreparedScene& p, const RenderSettings& s, RenderRun& run) -> std::unique_ptr<gpu::SceneMethod> {
      SplineStats st;
      if (s.uniformSampling) {  // the baseline makes its grids each frame: nothing to pre-sample
        run.spline = st;
        return std::make_unique<gpu::SplineMethod>(p.patches, std::vector<PatchSamples>{}, s.budget, s.pointSizeOffset,
                                                   gpu::SplineMethod::Sampling::Uniform, s.roundPoints);
      }
      auto t0 = std::chrono::steady_clock::now();
      PresampleOptions options;
      options.d0 = s.d0 > 0 ? s.d0 : defaultD0(*p.patches, s.presampleMetric);
      options.metric = s.presampleMetric;
      // Within the memory budget: each sample keeps 6 bytes, its drawn position and normal and the
      // GPU's copy (54), its region entry (12), and the triangulation holds about 100 while it is
      // made; and at most 16 M in all, so a small file of stacked patches cannot run for hours.
      const std::size_t patches = p.patches->patches.size();
      const double budget = double(s.load.maxMemory ? s.load.maxMemory : defaultMemoryBudget());
      const double affordable = std::min(budget / kPresampleBytesPerSample, double(kMaxPresamples));
      options.maxSamplesPerPatch = std::size_t(std::clamp(affordable / double(patches), 4.0, double(options.maxSamplesPerPatch)));
      std::vector<PatchSamples> samples = presamplePatches(*p.patches, options);
      run.timingsMs["build"] = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
      st.d0 = options.d0;
      for (const PatchSamples& ps : samples) st.patchesShortOfD0 += !ps.reachedD0;
      if (st.patchesShortOfD0)
        run.notes.push_back(s.input + ": " + std::to_string(st.patchesShortOfD0) + " of " + std::to_string(patches) +
                            " patches stopped before d0 (the 8-bit domain grid, or " + std::to_string(options.maxSamplesPerPatch) +
                            " samples a patch within the memory budget and the 16 M-sample cap)");
      run.spline = st;
      return std::make_unique<gpu::SplineMethod>(p.patches, std::move(samples), s.budget, s.pointSizeOffset,
                                                 gpu::SplineMethod::Sampling::Budget, s.roundPoints);
    };
    r.push_back(std::move(e));
  }
  {
    MethodEntry e;
    e.name = "tessellate";
    e.summary = "baseline and reference of the spline mode: every patch evaluated on a dense (u, v) grid, drawn as triangles";
    e.kinds = {SceneKind::Patches};
    e.makeGpu = [](const PreparedScene& p, const RenderSettings& s, RenderRun& run) -> std::unique_ptr<gpu::SceneMethod> {
      auto t0 = std::chrono::steady_clock::now();
      const int steps = s.tessellateSteps > 0 ? s.tessellateSteps : tessellationSteps(p.patches->patches.size());
      checkTessellation(*p.patches, steps, s);
      const PatchTessellation t = tessellatePatches(*p.patches, steps);
      run.timingsMs["mesh"] = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
      run.meshTriangles = t.mesh.triangles.size();
      return std::make_unique<gpu::MeshMethod>(t.mesh, t.normals, "tessellate");
    };
    r.push_back(std::move(e));
  }
  return r;
}

}  // namespace

bool MethodEntry::accepts(SceneKind kind) const { return std::find(kinds.begin(), kinds.end(), kind) != kinds.end(); }

const std::vector<MethodEntry>& methodRegistry() {
  static const std::vector<MethodEntry> registry = makeRegistry();
  return registry;
}

const MethodEntry* findMethod(const std::string& name) {
  for (const MethodEntry& e : methodRegistry())
    if (e.name == name) return &e;
  return nullptr;
}

const std::string& defaultMethod(SceneKind kind) {
  static const std::string volume = "pss", points = "points", slim = "slim", patches = "spline";
  switch (kind) {
    case SceneKind::Volume: return volume;
    case SceneKind::Points: return points;
    case SceneKind::Slim: return slim;
    case SceneKind::Patches: return patches;
  }
  return volume;
}

std::vector<std::string> methodsFor(SceneKind kind) {
  std::vector<std::string> out;
  for (const MethodEntry& e : methodRegistry())
    if (e.accepts(kind)) out.push_back(e.name);
  return out;
}

std::vector<std::string> methodNames() {
  std::vector<std::string> out;
  for (const MethodEntry& e : methodRegistry()) out.push_back(e.name);
  return out;
}

namespace {
std::string joinedNames(const std::vector<std::string>& names) {
  std::string s;
  for (const std::string& n : names) s += (s.empty() ? "" : ", ") + n;
  return s;
}
}  // namespace

const MethodEntry& resolveMethod(const std::string& name, SceneKind kind) {
  const std::string& wanted = name.empty() ? defaultMethod(kind) : name;
  const MethodEntry* e = findMethod(wanted);
  if (!e) throw UsageError("unknown method '" + wanted + "' (methods: " + joinedNames(methodNames()) + ")");
  if (!e->accepts(kind))
    throw UsageError("--method " + wanted + " does not render a " + sceneKindName(kind) + " scene; methods that do: " +
                     joinedNames(methodsFor(kind)));
  return *e;
}

}  // namespace isopoint
