#include "app/render_command.h"

#include "core/noise.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <iostream>

#include "app/image_output.h"
#include "core/occupancy.h"
#include "core/shading.h"
#include "gpu/pss_slice_method.h"
#include "gpu/raycast_method.h"
#include "gpu/mesh_method.h"
#include "volumes/mesh.h"
#include "gpu/renderer.h"

namespace isopoint {

namespace {

using Clock = std::chrono::steady_clock;
double msSince(Clock::time_point t0) { return std::chrono::duration<double, std::milli>(Clock::now() - t0).count(); }

// Prints "extract 40%" on stderr, but only once the stage has run for a second.
class ProgressPrinter {
 public:
  explicit ProgressPrinter(bool enabled) : enabled_(enabled), start_(Clock::now()) {}
  ~ProgressPrinter() {
    if (printed_) std::fprintf(stderr, "\n");
  }
  ProgressFn callback(const char* stage) {
    if (!enabled_) return {};
    return [this, stage](double f) {
      if (msSince(start_) < 1000.0) return;
      printed_ = true;  // the CPU backend reports from worker threads: a torn line at worst
      std::fprintf(stderr, "\r%s %3d%%", stage, int(std::lround(100 * f)));
      std::fflush(stderr);
    };
  }

 private:
  bool enabled_;
  std::atomic<bool> printed_{false};
  Clock::time_point start_;
};

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.size() % 2 ? v[v.size() / 2] : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]);
}

}  // namespace

ShadingOptions shadingFor(const RenderSettings& s, const Grid& grid) {
  ShadingOptions o = s.shading;
  o.curvatureScale = 4.0 * grid.minSpacing();
  return o;
}

const char* methodName(const RenderSettings& s) {
  if (s.raycast) return "raycast";
  if (s.mesh) return "mesh";
  return s.pss.method == PssMethod::Predictor ? "predictor" : "pss";
}

double defaultIso(const Grid& grid) {
  if (grid.suggestedIso) return *grid.suggestedIso;
  auto [lo, hi] = finiteRange(grid.values);
  if (!(hi > lo)) return lo;
  const int bins = 256;
  std::vector<double> hist(bins, 0.0);
  for (float v : grid.values)
    if (std::isfinite(v)) hist[std::min(bins - 1, int((v - lo) / (hi - lo) * bins))] += 1;
  double total = 0, sumAll = 0;
  for (int i = 0; i < bins; ++i) {
    total += hist[i];
    sumAll += i * hist[i];
  }
  double wB = 0, sumB = 0, best = -1;
  int bestBin = bins / 2;
  for (int i = 0; i < bins; ++i) {
    wB += hist[i];
    if (wB == 0) continue;
    double wF = total - wB;
    if (wF == 0) break;
    sumB += i * hist[i];
    double mB = sumB / wB, mF = (sumAll - sumB) / wF;
    double between = wB * wF * (mB - mF) * (mB - mF);
    if (between > best) {
      best = between;
      bestBin = i;
    }
  }
  return lo + (bestBin + 1.0) / bins * (hi - lo);
}

std::unique_ptr<PreparedVolume> prepareVolume(Grid grid, const RenderSettings& s, RenderRun& run) {
  run.nonFiniteVoxels = sanitizeNonFinite(grid);
  if (run.nonFiniteVoxels)
    run.notes.push_back(std::to_string(run.nonFiniteVoxels) + " NaN/Inf voxels were replaced by the nearest finite bound");
  run.dims = grid.dims;
  run.spacing = grid.spacing;
  if (s.valueRange) {
    grid.nominalMin = s.valueRange->x;
    grid.nominalMax = s.valueRange->y;
  }
  const double range = grid.nominalRange() > 0 ? grid.nominalRange() : 1.0;
  run.valueRange = {grid.nominalMin, grid.nominalMin + range};
  auto [vmin, vmax] = finiteRange(grid.values);
  if (s.gradientThreshold) {
    run.surface.kind = SurfaceKind::Gradient;
    run.surface.threshold = *s.gradientThreshold;
  } else {
    run.surface.kind = SurfaceKind::Iso;
    run.surface.iso = s.iso ? *s.iso : defaultIso(grid);
    run.surface.threshold = s.pss.tau * range;
    if (run.surface.iso < vmin || run.surface.iso > vmax) {
      char buf[256];
      std::snprintf(buf, sizeof buf, "iso %g lies outside the value range [%g, %g]: the image is empty", run.surface.iso,
                    vmin, vmax);
      run.notes.emplace_back(buf);
    }
  }

  auto t0 = Clock::now();
  run.noiseEstimate = estimateNoise(grid);
  run.pss = s.pss;
  if (s.autoWindow)
    run.pss.window = run.noiseEstimate >= kBoxWindowNoiseFraction * range ? NeighbourWindow::Box : NeighbourWindow::Smooth;
  if (s.smooth) grid = binomialSmooth(grid);
  if ((s.raycast || s.mesh) && run.surface.kind != SurfaceKind::Iso)
    throw std::invalid_argument(std::string("--method ") + methodName(s) + " renders iso-surfaces only");
  if (s.mesh && s.backend == "cpu") throw std::invalid_argument("--method mesh draws with GL: use --backend gpu");
  auto out = std::make_unique<PreparedVolume>();
  out->grid = std::move(grid);
  out->gradient = sobelGradient(out->grid);
  out->maxGradient = maxGradientNorm(out->gradient);
  out->occupancy = std::make_unique<BrickOccupancy>(out->grid, out->gradient, run.surface, out->maxGradient);
  auto& occupancy = out->occupancy;
  run.timingsMs["fields"] = msSince(t0);
  run.bricks = occupancy->brickCount();
  run.occupiedBricks = occupancy->occupiedCount();

  return out;
}

std::unique_ptr<gpu::ExtractionMethod> makeExtractionMethod(gpu::Context& ctx, const PreparedVolume& prepared,
                                                            const RenderSettings& s, RenderRun& run) {
  PssVolume vol = prepared.volume(run.surface);
  if (s.mesh) {
    // The extraction is the mesh's own stage ("mesh" in timings); "extract" is then its draw.
    auto tm = Clock::now();
    TriangleMesh mesh = extractIsoMesh(prepared.grid, run.surface.iso);
    run.timingsMs["mesh"] = msSince(tm);
    run.meshTriangles = mesh.triangles.size();
    return std::make_unique<gpu::MeshMethod>(ctx, vol, mesh);
  }
  if (s.raycast) return std::make_unique<gpu::RaycastMethod>(ctx, vol, *prepared.occupancy, s.raycastParams, s.precision);
  return std::make_unique<gpu::PssSliceMethod>(ctx, vol, *prepared.occupancy, run.pss, s.precision);
}

RenderRun renderGrid(Grid input, const RenderSettings& s, gpu::Context* sharedContext) {
  RenderRun run;
  auto tTotal = Clock::now();
  std::unique_ptr<PreparedVolume> prepared = prepareVolume(std::move(input), s, run);
  const Grid& grid = prepared->grid;
  const std::vector<glm::vec3>& gradient = prepared->gradient;
  const BrickOccupancy& occupancy = *prepared->occupancy;
  const PssParams& params = run.pss;
  Camera camera(s.camera, grid.boxMin(), grid.boxMax(), s.width, s.height);
  run.camera = camera;
  PssVolume vol = prepared->volume(run.surface);
  const PssConstants constants = pssConstants(params, grid);
  SlicePlan plan = makeSlicePlan(camera, grid, constants.b);
  run.slices = plan.count;
  ProgressPrinter printer(s.progress);

  if (s.backend == "cpu") {
    run.renderer = "cpu";
    run.timingsMs["upload"] = 0.0;
    auto t1 = Clock::now();
    if (s.raycast)
      run.hits = raycastCpu(grid, gradient, occupancy, run.surface.iso, s.raycastParams, camera);
    else
      run.hits = extractCpu(vol, params, camera, occupancy, plan, run.stats, printer.callback("extract"));
    run.timingsMs["extract"] = msSince(t1);
    auto t2 = Clock::now();
    run.rgba = shadeCpu(run.hits, camera, shadingFor(s, grid));
    run.timingsMs["shade"] = msSince(t2);
  } else if (s.backend == "gpu") {
    std::unique_ptr<gpu::Context> own;
    if (!sharedContext) own = gpu::createHeadlessContext(s.gl);
    gpu::Context& ctx = sharedContext ? *sharedContext : *own;
    run.renderer = ctx.renderer();
    auto t1 = Clock::now();
    std::unique_ptr<gpu::ExtractionMethod> methodPtr = makeExtractionMethod(ctx, *prepared, s, run);
    gpu::ExtractionMethod& method = *methodPtr;
    glFinish();
    run.timingsMs["upload"] = msSince(t1) - (s.mesh ? run.timingsMs["mesh"] : 0.0);
    gpu::Renderer renderer(ctx, s.width, s.height);
    renderer.setShading(shadingFor(s, grid));
    gpu::FrameResult frame = renderer.render(method, camera, printer.callback("extract"));
    run.timingsMs["compile"] = frame.compileMs;
    // With frames > 1 the first frame is the warm-up and the stage times are medians of the rest.
    std::vector<double> extract{frame.extractMs}, shade{frame.shadeMs};
    for (int f = 1; f < s.frames; ++f) {
      if (f == 1) extract.clear(), shade.clear();
      gpu::FrameResult again = renderer.render(method, camera);
      extract.push_back(again.extractMs);
      shade.push_back(again.shadeMs);
    }
    run.timingsMs["extract"] = median(extract);
    run.timingsMs["shade"] = median(shade);
    run.hits = std::move(frame.hits);
    run.rgba = std::move(frame.rgba);
    run.timingsMs["total"] = msSince(tTotal);
    if (s.countFragments && !s.raycast && !s.mesh) {
      // Not part of the frame: a second pass that counts what the timed pass shaded.
      auto tc = Clock::now();
      run.stats = renderer.countFragments(method, camera);
      run.timingsMs["count"] = msSince(tc);
    }
  } else {
    throw std::invalid_argument("unknown backend '" + s.backend + "' (expected gpu or cpu)");
  }
  if (!run.timingsMs.count("total")) run.timingsMs["total"] = msSince(tTotal);
  run.hitPixels = run.hits.hitCount();
  run.nanPixels = countNonFinite(run.hits);
  if (grid.truth) run.error = measureError(run.hits, camera, grid, *grid.truth);
  return run;
}

double renderBytesPerVoxel(const RenderSettings& s) {
  const double texture = s.precision == gpu::TexturePrecision::F32 ? 16 : s.precision == gpu::TexturePrecision::F16 ? 8 : 4;
  double bytes = 4 /* grid */ + 12 /* gradient */ + 16 /* staging texels */ + texture;
  if (s.smooth) bytes += 4;
  if (s.mesh) bytes += 8;  // OpenVDB's copy of the grid for volumeToMesh
  if (s.backend == "cpu") bytes = 4 + 12 + (s.smooth ? 4 : 0);
  return bytes;
}

RenderRun runRender(const RenderSettings& s) {
  if (!s.output.empty() && !isSupportedImagePath(s.output))
    throw std::invalid_argument(s.output + ": unsupported image type (use .png or .exr)");
  auto t0 = Clock::now();
  LoadOptions load = s.load;
  load.bytesPerVoxel = renderBytesPerVoxel(s);
  Grid grid = loadVolume(s.input, load);
  double loadMs = msSince(t0);
  RenderRun run = renderGrid(std::move(grid), s);
  run.timingsMs["load"] = loadMs;
  run.timingsMs["total"] += loadMs;
  if (!s.output.empty()) writeImage(s.output, run.rgba, run.hits, *run.camera);
  if (!s.report.empty()) writeFileAtomically(s.report, renderReportJson(s, run));
  return run;
}

}  // namespace isopoint
