#include "app/render_command.h"

#include "core/huge_pages.h"
#include "core/slim_crests.h"
#include "core/slim_lod.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>

#include "app/image_output.h"
#include "core/compositing.h"
#include "core/overlays.h"
#include "core/slim_render.h"
#include "core/value_colouring.h"
#include "volumes/colour_table.h"
#include "core/atomic_file.h"
#include "core/noise.h"
#include "core/occupancy.h"
#include "core/shading.h"
#include "gpu/mesh_method.h"
#include "gpu/renderer.h"
#include "gpu/spline_method.h"
#include "volumes/scenes.h"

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

// --fit-smooth: whether the cell fits see a smoothed copy. They serve the cell scheme of
// iso-surfaces (pss, predictor, and the SLIM and extract samples, which are its fits); --smooth
// smooths everything already; auto: white noise of kFitSmoothNoiseFraction or a sharp profile.
bool fitsAreSmoothed(const RenderSettings& s, const MethodEntry& method, const RenderRun& run, double whiteNoise) {
  const bool cellFits = run.surface.kind == SurfaceKind::Iso && !s.smooth &&
                        ((method.pssParameters && run.pss.scheme == PssScheme::Cells) || method.name == "slim");
  if (!cellFits || s.fitSmooth == FitSmooth::Off) return false;
  return s.fitSmooth == FitSmooth::On || whiteNoise >= kFitSmoothNoiseFraction || run.sharpness >= kFitSmoothSharpness;
}

// The smoothed copy the fits see: `passes` binomial passes with linear borders, its own occupancy
// and near-surface gradient.
std::unique_ptr<PreparedVolume::FitSource> makeFitSource(const Grid& grid, const SurfaceSpec& surface, int passes) {
  auto fit = std::make_unique<PreparedVolume::FitSource>();
  fit->passes = passes;
  fit->grid = binomialSmooth(grid, SmoothBorder::Linear);
  for (int pass = 1; pass < passes; ++pass) fit->grid = binomialSmooth(fit->grid, SmoothBorder::Linear);
  fit->occupancy = std::make_unique<BrickOccupancy>(fit->grid, std::vector<glm::vec3>{}, surface, 0.0);
  fit->gradient = GradientField::nearSurface(fit->grid, *fit->occupancy);
  fit->maxGradient = fit->gradient.maxNorm();
  return fit;
}

std::unique_ptr<PreparedVolume> prepareVolume(Grid grid, const RenderSettings& s, const MethodEntry& method, RenderRun& run) {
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
    if (method.isoOnly) throw UsageError("--method " + method.name + " renders iso-surfaces only (not --gradient)");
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
  const NoiseEstimate noise = estimateNoiseAndStructure(grid);
  run.noiseEstimate = noise.deviation;
  run.noiseDifferences = noise.differenceDeviation;
  if (run.surface.kind == SurfaceKind::Iso) run.sharpness = profileSharpness(grid, run.surface.iso);
  // The automatic choices smooth only what reads as white noise (core/noise.h): a field whose
  // detail is a few voxels long keeps the unsmoothed fits and the smooth window.
  const double whiteNoise = noise.whiteDeviation() / range;
  run.pss = s.pss;
  run.pss.crossingOrder = resolvedCrossingOrder(run.pss);
  if (s.autoWindow)
    run.pss.window = autoWindowIsBox(whiteNoise, grid.spacing) ? NeighbourWindow::Box : NeighbourWindow::Smooth;
  run.fitSmoothed = fitsAreSmoothed(s, method, run, whiteNoise);
  // On clean anisotropic voxels the fits' normals lose to the gradient's (the 3 : 1 torus 3.07
  // against 1.65 degrees at the same hits); under noise the fits' normals win by far (README).
  // Only the cell scheme reads it, so only its report says "gradient".
  const bool cellScheme = run.surface.kind == SurfaceKind::Iso && method.pssParameters && run.pss.scheme == PssScheme::Cells;
  run.pss.gradientNormals = cellScheme && (s.normals == NormalSource::Gradient ||
                                           (s.normals == NormalSource::Auto && spacingIsAnisotropic(grid.spacing) &&
                                            whiteNoise < kFitSmoothNoiseFraction));
  // Past the trilinear silhouette: coverage 0.9937 -> 1.0000 on the 5 : 1 torus, but each ray that
  // passes a crossing brick without crossing pays for the look (the 512^2 demo's frame 1.2-1.4x for
  // 4 more pixels), so by default only where the coarse axis makes the shortfall worth it (README).
  run.pss.fitSilhouettes = cellScheme && (s.silhouette == RenderSettings::Silhouette::Fits ||
                                          (s.silhouette == RenderSettings::Silhouette::Auto && spacingIsAnisotropic(grid.spacing)));
  if (run.fitSmoothed) {
    // The smoothed fits take the smooth window (the box's equal weights bias a curved fit inward)
    // and, on voxels under 2 : 1, the widest one: its error fell with the radius up to 4 under
    // noise while on 3 : 1 voxels, sized in the largest spacing, 4 rounded the shapes (README).
    if (s.autoWindow) run.pss.window = NeighbourWindow::Smooth;
    if (s.autoRadius && !spacingIsAnisotropic(grid.spacing)) run.pss.radius = kFitSmoothRadius;
  }
  if (s.smooth) grid = binomialSmooth(grid);
  auto out = std::make_unique<PreparedVolume>();
  if (run.fitSmoothed) {
    out->fitSource = makeFitSource(grid, run.surface, fitSmoothPasses(std::max(whiteNoise, run.noiseEstimate / range), grid.spacing));
    run.fitSourceBytes = out->fitSource->gradient.bytes() + out->fitSource->grid.voxelCount() * sizeof(float);
  }
  out->grid = std::move(grid);
  out->surface = run.surface;
  if (run.surface.kind == SurfaceKind::Iso) {
    // An iso-surface's occupancy needs only the values; the gradient is then kept near it.
    out->occupancy = std::make_unique<BrickOccupancy>(out->grid, std::vector<glm::vec3>{}, run.surface, 0.0);
    out->gradient = GradientField::nearSurface(out->grid, *out->occupancy);
    out->maxGradient = out->gradient.maxNorm();
  } else {
    out->gradient = GradientField::dense(out->grid);
    out->maxGradient = out->gradient.maxNorm();
    out->occupancy = std::make_unique<BrickOccupancy>(out->grid, out->gradient.denseValues(), run.surface, out->maxGradient);
  }
  run.timingsMs["fields"] = msSince(t0);
  run.gradientBytes = out->gradient.bytes();
  run.gradientStored = out->gradient.storedFraction();
  // The load's budget check counted the grid and what is built per voxel; the gradient's share is
  // known only now (README "Memory").
  const std::uint64_t budget = s.load.maxMemory ? s.load.maxMemory : defaultMemoryBudget();
  const double need = double(out->grid.voxelCount()) * renderBytesPerVoxel(s) + double(run.gradientBytes) +
                      double(run.fitSmoothed ? run.fitSourceBytes : 0);
  if (need > double(budget))
    throw VolumeError(s.input, "rendering needs " + formatBytes(need) + " (" + formatBytes(double(run.gradientBytes)) +
                                   " of them the gradient near the surface" +
                                   (run.fitSmoothed ? ", " + formatBytes(double(run.fitSourceBytes)) +
                                                          " the smoothed copy the fits see (--fit-smooth off drops it)"
                                                    : std::string()) +
                                   "), more than the memory budget of " + formatBytes(double(budget)) + " (--max-memory)");
  run.bricks = out->occupancy->brickCount();
  run.voxels = out->grid.voxelCount();
  run.occupiedBricks = out->occupancy->occupiedCount();
  return out;
}

}  // namespace

std::uint64_t RenderRun::counter(const std::string& name) const {
  for (const auto& [n, v] : counters)
    if (n == name) return v;
  return 0;
}

void PreparedVolume::releaseDisposableGradients() {
  if (!hostGradientsDisposable) return;
  gradient.release();
  if (fitSource) {
    fitSource->gradient.release();
    // The smoothed copy feeds only the fits, which are built by now.
    if (hostValuesDisposable) std::vector<float>().swap(fitSource->grid.values);
  }
  // The fits' per-thread work is freed too: without the trim the arenas keep ~130 MB of it (the
  // CT-sized crop) resident through the upload.
  trimHeap();
}

void PreparedVolume::releaseDisposableValues() {
  if (hostValuesDisposable) std::vector<float>().swap(grid.values);
}

PssVolume PreparedVolume::fitVolume() const {
  if (!fitSource) return volume();
  PssVolume v{fitSource->grid, fitSource->gradient, fitSource->maxGradient, surface};
  v.prefilterVariance = double(fitSource->passes) * kBinomialVariance * grid.spacing * grid.spacing;
  return v;
}

double defaultIso(const Grid& grid) { return grid.suggestedIso ? *grid.suggestedIso : otsuThreshold(grid); }

Bounds PreparedScene::truthBox() const {
  if (kind == SceneKind::Volume) return bounds;
  // Sampled points stop short of the surface's extremes: widen by two spacings.
  Bounds b = bounds;
  b.lo -= glm::dvec3(2.0 * pointSpacing);
  b.hi += glm::dvec3(2.0 * pointSpacing);
  return b;
}

CameraSpec PreparedScene::resolvedSpec(const CameraSpec& spec, int width, int height) const {
  CameraSpec r = resolveView(spec, patient.has_value());
  if (r.fitDistance) r.distance = fittingDistance(r, width, height);
  r.fitDistance = false;
  return r;
}

Camera PreparedScene::camera(const CameraSpec& spec, int width, int height) const {
  return Camera(resolvedSpec(spec, width, height), bounds.lo, bounds.hi, width, height,
                patient ? patient->rotation : glm::dmat3(1.0));
}

ShadingOptions shadingFor(const RenderSettings& s, const PreparedScene& scene) {
  ShadingOptions o = s.shading;
  o.reflectivity = s.reflect ? s.reflectivity : 0.0;
  o.curvatureScale = 4.0 * (scene.kind == SceneKind::Volume ? scene.volume->grid.minSpacing() : scene.pointSpacing);
  return o;
}

int tessellationSteps(std::size_t patches) {
  return std::clamp(int(std::sqrt(5e5 / double(std::max<std::size_t>(patches, 1)))), 2, 32);
}

std::string methodName(const RenderSettings& s, SceneKind kind) { return s.method.empty() ? defaultMethod(kind) : s.method; }

std::unique_ptr<PreparedScene> prepareScene(Scene scene, const RenderSettings& s, RenderRun& run) {
  const MethodEntry& method = resolveMethod(s.method, scene.kind());
  if (s.shadows && !(scene.kind() == SceneKind::Points && method.name == "pss"))
    throw UsageError("--shadows: shadow rays are traced by the point PSS only (--method pss on a point cloud)");
  if (s.reflect && !(scene.kind() == SceneKind::Points && method.name == "pss"))
    throw UsageError("--reflect: mirror rays are traced by the point PSS only (--method pss on a point cloud)");
  run.method = method.name;
  run.sceneKind = scene.kind();
  if (s.backend == "cpu" && !method.hasCpuTwin())
    throw UsageError("--method " + method.name + " has no CPU twin: use --backend gpu");
  auto out = std::make_unique<PreparedScene>();
  out->kind = scene.kind();
  out->bounds = scene.bounds();
  out->lengthUnit = scene.lengthUnit();
  if (scene.kind() == SceneKind::Volume) {
    out->truth = scene.grid().truth;
    if (!s.axesCode.empty()) {
      try {
        scene.grid().directions = directionsFromCode(s.axesCode);
      } catch (const std::invalid_argument& e) {
        throw UsageError(std::string("--axes: ") + e.what());
      }
      scene.grid().space = "RAS";
    }
    if (s.patientSpace && scene.grid().space == "RAS") {
      try {
        run.patient = placeInPatientSpace(scene.grid());
      } catch (const std::invalid_argument& e) {
        throw VolumeError(s.input, std::string("cannot place the volume in patient space: ") + e.what() + " (--space index draws it in its own axes)");
      }
      out->patient = run.patient->frame;
      if (run.patient->mirrored) {
        out->truth = nullptr;  // the truth is defined in the file's index axes, which are now reversed in x
        run.notes.emplace_back("left-handed directions: the x axis is reversed to draw the volume in patient space");
      }
      if (run.patient->shearDeg > 0.01) {
        char buf[160];
        std::snprintf(buf, sizeof buf, "the directions are %.2f degrees from orthogonal: drawn with the nearest rotation", run.patient->shearDeg);
        run.notes.emplace_back(buf);
      }
    }
    out->volume = prepareVolume(std::move(scene.grid()), s, method, run);
  } else if (scene.kind() == SceneKind::Patches) {
    run.patches = scene.patchSet().patches.size();
    out->patches = std::make_shared<const PatchSet>(std::move(scene.patchSet()));
  } else if (scene.kind() == SceneKind::Slim) {
    out->pointSpacing = scene.defaults().pointSpacing;
    out->slim = std::make_shared<const SlimModel>(std::move(scene.model()));
  } else {
    auto t0 = Clock::now();
    out->truth = scene.cloud().truth;
    out->pointSpacing = scene.defaults().pointSpacing;
    run.points = scene.cloud().size();
    run.normals = scene.cloud().hasNormals();
    run.pointSpacing = out->pointSpacing;
    out->cloud = std::make_shared<const PointCloud>(std::move(scene.cloud()));
    run.timingsMs["fields"] = msSince(t0);
  }
  return out;
}

std::unique_ptr<gpu::SceneMethod> makeSceneMethod(const PreparedScene& prepared, const RenderSettings& s, RenderRun& run) {
  return resolveMethod(s.method, prepared.kind).makeGpu(prepared, s, run);
}

ColourSource loadColourSource(const RenderSettings& s) {
  ColourSource out;
  const ColourMap mode = s.shading.colourMap;
  if (mode != ColourMap::Value && mode != ColourMap::Labels) {
    if (!s.colour.volume.empty() || !s.colour.labelTable.empty())
      throw UsageError("--colour-volume and --label-table apply to --colour value or labels");
    return out;
  }
  if (!s.colour.labelTable.empty()) {
    if (mode != ColourMap::Labels) throw UsageError("--label-table applies to --colour labels");
    out.palette = loadColourTable(s.colour.labelTable);
  }
  if (!s.colour.volume.empty()) {
    Scene scene = loadScene(s.colour.volume, s.load, 0.0);
    if (scene.kind() != SceneKind::Volume)
      throw VolumeError(s.colour.volume, "--colour-volume needs a volume, not a " + std::string(sceneKindName(scene.kind())) + " scene");
    out.grid = std::move(scene.grid());
    (void)sanitizeNonFinite(*out.grid);
    if (s.patientSpace && out.grid->space == "RAS") {
      try {
        out.frame = placeInPatientSpace(*out.grid).frame;
      } catch (const std::invalid_argument& e) {
        throw VolumeError(s.colour.volume, std::string("cannot place the volume in patient space: ") + e.what());
      }
    }
  }
  return out;
}

std::vector<std::uint8_t> shadeByValue(const HitImage& hits, const Camera& camera, const PreparedScene& p, const RenderSettings& s,
                                       const ColourSource& src, std::optional<glm::dvec2>* rangeUsed) {
  const ColourMap mode = s.shading.colourMap;
  ValueColouring c;
  c.mode = mode == ColourMap::Labels ? ValueColouring::Mode::Labels : ValueColouring::Mode::Value;
  if (src.grid) {
    c.volume = &*src.grid;
    c.hitsToWorld = p.patient;
    c.volumeToWorld = src.frame;
  } else if (p.volume) {
    c.volume = &p.volume->grid;
  } else {
    throw UsageError(std::string("--colour ") + (mode == ColourMap::Labels ? "labels" : "value") + " on a " + sceneKindName(p.kind) +
                     " scene needs --colour-volume FILE");
  }
  c.map = s.colour.map;
  if (src.palette) c.palette = &*src.palette;
  c.depth = s.colour.depth;
  if (c.mode == ValueColouring::Mode::Value) {
    c.range = s.colour.range ? *s.colour.range : robustRange(hitValues(hits, camera, c));
    if (rangeUsed) *rangeUsed = c.range;
  }
  const ShadingOptions o = shadingFor(s, p);
  const std::vector<glm::vec3> bases = valueBaseColours(hits, camera, c, o.baseColour);
  return shadeCpu(hits, camera, o, &bases);
}

bool isSlimCurvatureMap(ColourMap map) {
  return map == ColourMap::MeanCurvature || map == ColourMap::GaussianCurvature || map == ColourMap::MaxCurvature;
}

std::vector<std::uint8_t> shadeBySlimCurvature(const HitImage& hits, const Camera& camera, const SlimModel& model,
                                               const PreparedScene& p, const RenderSettings& s, std::optional<glm::dvec2>* rangeUsed) {
  const ColourMap map = s.shading.colourMap;
  const SlimCurvature which = map == ColourMap::MeanCurvature ? SlimCurvature::Mean
                              : map == ColourMap::GaussianCurvature ? SlimCurvature::Gaussian : SlimCurvature::Max;
  const SlimIndex index(model, slimLodCut(model, slimCoverDeviations(model), camera, s.slimLod));  // the surfels the frame drew
  const std::vector<double> c = slimPixelCurvature(model, index, camera, hits, which);
  glm::dvec2 range;
  if (s.colour.range) {
    range = *s.colour.range;
  } else {
    // Symmetric about 0, so that white is flat: the 90th percentile of |c| over the hits (edges
    // and creases reach far beyond the body's curvature; they saturate).
    std::vector<double> magnitudes;
    for (double v : c)
      if (std::isfinite(v)) magnitudes.push_back(std::abs(v));
    std::sort(magnitudes.begin(), magnitudes.end());
    const double m = magnitudes.empty() ? 1.0 : magnitudes[std::size_t(0.9 * double(magnitudes.size() - 1))];
    range = m > 0 ? glm::dvec2(-m, m) : glm::dvec2(-1.0, 1.0);
  }
  if (rangeUsed) *rangeUsed = range;
  const ShadingOptions o = shadingFor(s, p);
  std::vector<glm::vec3> bases(c.size(), o.baseColour);
  for (std::size_t i = 0; i < c.size(); ++i)
    if (std::isfinite(c[i])) bases[i] = colourMapAt(ColourMapName::CoolWarm, (c[i] - range.x) / (range.y - range.x));
  return shadeCpu(hits, camera, o, &bases);
}

namespace {

// The frame's choice, and its points against the dense tessellation drawn with the same renderer
// and camera: holes, and the distance of each drawn pixel to the surface in pixels.
SplineStats splineStats(const gpu::SplineMethod& method, const PreparedScene& p, const RenderSettings& s, gpu::Renderer& renderer,
                        const Camera& camera, const HitImage& hits, const RenderRun& run) {
  const SplineFrame& f = method.frame();
  SplineStats st = run.spline.value_or(SplineStats{});
  st.patches = f.patchSizes.size();
  st.samples = method.sampleCount();
  st.pointsDrawn = f.total;
  st.budget = s.budget;
  st.pointSizeMin = f.minSize + s.pointSizeOffset;
  st.pointSizeMax = f.maxSize + s.pointSizeOffset;
  st.budgetMet = f.budgetMet;
  st.selectMs = method.selectMs();
  const SplineBound bound = method.bound();
  st.boundMeanPx = bound.meanPx;
  st.boundMaxPx = bound.maxPx;
  // the reference: finer than the default tessellation, within about two million triangles
  const int steps = std::clamp(int(std::sqrt(1e6 / double(p.patches->patches.size()))), 1, 48);
  const PatchTessellation t = tessellatePatches(*p.patches, std::max(s.tessellateSteps, steps));
  gpu::MeshMethod reference(t.mesh, t.normals, "tessellate");
  const gpu::FrameResult ref = renderer.render(reference, camera);
  const ReferenceError e = compareWithReference(hits, ref.hits, camera, (st.pointSizeMax + 1) / 2);
  st.screenErrorMeanPx = e.meanPx;
  st.screenErrorMaxPx = e.maxPx;
  st.referenceCoverage = e.coverage;
  st.referenceHoles = e.holes;
  st.referenceSeeThrough = e.seeThrough;
  return st;
}

// --ridges: the crest pixels of the SLIM's blended curvature painted over the shaded frame, ridges
// blue and ravines red as paper 002's Fig. 12.
void drawSlimCrests(RenderRun& run, const RenderSettings& s, const Camera& camera) {
  if (!s.slimCrests || !run.slimModel) return;
  const SlimModel& model = *run.slimModel;
  const SlimIndex index(model, slimLodCut(model, slimCoverDeviations(model), camera, s.slimLod));  // the surfels the frame drew
  const Bounds b = model.bounds();
  const SlimCrests c = slimCrestLines(run.hits, camera, slimPixelPrincipal(model, index, camera, run.hits), s.crestThreshold,
                                      0.5 * glm::length(b.hi - b.lo));
  for (std::size_t i = 0; i < c.pixels.size(); ++i) {
    if (c.pixels[i] == Crest::None) continue;
    const bool ridge = c.pixels[i] == Crest::Ridge;
    std::uint8_t* px = &run.rgba[4 * i];
    px[0] = ridge ? 30 : 220, px[1] = ridge ? 80 : 40, px[2] = ridge ? 230 : 30;
  }
  run.crests = RenderRun::Crests{c.threshold, c.ridges, c.ravines};
}

// Each hit's base colour from the sampled volume, and the frame shaded again with them.
void applyValueColour(RenderRun& run, const PreparedScene& p, const RenderSettings& s, const Camera& camera, const ColourSource& src) {
  const ColourMap mode = s.shading.colourMap;
  if (isSlimCurvatureMap(mode)) {
    run.rgba = shadeBySlimCurvature(run.hits, camera, *run.slimModel, p, s, &run.colourRange);
    run.colourMapUsed = ColourMapName::CoolWarm;
    return;
  }
  if (mode != ColourMap::Value && mode != ColourMap::Labels) return;
  run.rgba = shadeByValue(run.hits, camera, p, s, src, &run.colourRange);
  run.colourMapUsed = s.colour.map;
}

RenderRun renderSurface(Scene scene, const RenderSettings& s, gpu::Context* sharedContext, const ColourSource& colours) {
  RenderRun run;
  auto tTotal = Clock::now();
  std::unique_ptr<PreparedScene> prepared = prepareScene(std::move(scene), s, run);
  const MethodEntry& entry = resolveMethod(s.method, prepared->kind);
  // One GL method, then only frames: its host gradients can go before the texture upload.
  if (prepared->volume && s.backend != "cpu") {
    prepared->volume->hostGradientsDisposable = true;
    const bool colourReadsOwnValues =
        (s.shading.colourMap == ColourMap::Value || s.shading.colourMap == ColourMap::Labels) && !colours.grid;
    prepared->volume->hostValuesDisposable = !colourReadsOwnValues;
  }
  if (isSlimCurvatureMap(s.shading.colourMap) && entry.name != "slim")
    throw UsageError("--colour mean, gaussian and kmax show SLIM's blended curvature: use --method slim");
  if (s.slimCrests && entry.name != "slim") throw UsageError("--ridges draws SLIM's crest lines: use --method slim");
  Camera camera = prepared->camera(s.camera, s.width, s.height);
  run.camera = camera;
  run.cameraSpec = prepared->resolvedSpec(s.camera, s.width, s.height);
  if (prepared->kind == SceneKind::Volume)
    run.slices = makeSlicePlan(camera, prepared->volume->grid, pssConstants(run.pss, prepared->volume->grid).b).count;
  ProgressPrinter printer(s.progress);

  if (s.backend == "cpu") {
    run.renderer = "cpu";
    run.timingsMs["upload"] = 0.0;
    auto t1 = Clock::now();
    run.hits = entry.runCpu(*prepared, s, camera, run, printer.callback("extract"));
    run.timingsMs["extract"] = msSince(t1);
    auto t2 = Clock::now();
    run.rgba = shadeCpu(run.hits, camera, shadingFor(s, *prepared));
    run.timingsMs["shade"] = msSince(t2);
  } else {
    std::unique_ptr<gpu::Context> own;
    if (!sharedContext) own = gpu::createHeadlessContext(s.gl);
    gpu::Context& ctx = sharedContext ? *sharedContext : *own;
    run.renderer = ctx.renderer();
    auto t1 = Clock::now();
    std::unique_ptr<gpu::SceneMethod> method = entry.makeGpu(*prepared, s, run);
    ctx.finish();
    run.timingsMs["upload"] = msSince(t1) - (run.timingsMs.count("mesh") ? run.timingsMs["mesh"] : 0.0) -
                              (run.timingsMs.count("build") ? run.timingsMs["build"] : 0.0);
    gpu::Renderer renderer(s.width, s.height);
    renderer.setShading(shadingFor(s, *prepared));
    gpu::FrameResult frame = renderer.render(*method, camera, printer.callback("extract"));
    run.timingsMs["compile"] = frame.compileMs;
    // With frames > 1 the first frame is the warm-up and the stage times are medians of the rest.
    std::vector<double> prepare{frame.prepareMs}, extract{frame.extractMs}, shade{frame.shadeMs};
    for (int f = 1; f < s.frames; ++f) {
      if (f == 1) prepare.clear(), extract.clear(), shade.clear();
      gpu::FrameResult again = renderer.render(*method, camera);
      prepare.push_back(again.prepareMs);
      extract.push_back(again.extractMs);
      shade.push_back(again.shadeMs);
    }
    run.timingsMs["prepare"] = median(prepare);
    run.timingsMs["extract"] = median(extract);
    run.timingsMs["shade"] = median(shade);
    if (const auto* spline = dynamic_cast<const gpu::SplineMethod*>(method.get()))
      run.spline = splineStats(*spline, *prepared, s, renderer, camera, frame.hits, run);
    run.hits = std::move(frame.hits);
    run.rgba = std::move(frame.rgba);
    run.timingsMs["total"] = msSince(tTotal);
    if (s.countFragments && !entry.counters.empty()) {
      // Not part of the frame: a second pass that counts what the timed pass drew.
      auto tc = Clock::now();
      run.counters = renderer.countFragments(*method, camera);
      run.counted = true;
      run.timingsMs["count"] = msSince(tc);
    }
  }
  if (!run.timingsMs.count("total")) run.timingsMs["total"] = msSince(tTotal);
  run.hitPixels = run.hits.hitCount();
  run.nanPixels = countNonFinite(run.hits);
  const auto& names = entry.counters;
  if (std::find(names.begin(), names.end(), "fallback") != names.end()) {
    std::uint64_t fallback = 0;
    for (std::size_t i = 0; i < run.hits.normal.size(); ++i)
      fallback += run.hits.position[i].w > 0.5f && run.hits.normal[i].w > 0.5f;
    run.counters.emplace_back("fallback", fallback);
  }
  if (std::find(names.begin(), names.end(), "blended") != names.end()) {
    std::uint64_t blended = 0;
    for (std::size_t i = 0; i < run.hits.normal.size(); ++i)
      blended += run.hits.position[i].w > 0.5f && !(run.hits.normal[i].w > 0.5f);
    run.counters.emplace_back("blended", blended);
  }
  if (prepared->truth) run.error = measureError(run.hits, camera, prepared->truthBox(), prepared->lengthUnit, *prepared->truth);
  applyValueColour(run, *prepared, s, camera, colours);
  drawSlimCrests(run, s, camera);
  return run;
}

// Sums the layers' stage times and counts into the first layer's run.
void mergeLayer(RenderRun& into, const RenderRun& layer) {
  for (const auto& [k, v] : layer.timingsMs) into.timingsMs[k] += v;
  for (const auto& counter : layer.counters) {
    auto it = std::find_if(into.counters.begin(), into.counters.end(), [&](const auto& c) { return c.first == counter.first; });
    if (it == into.counters.end()) into.counters.push_back(counter);
    else it->second += counter.second;
  }
  for (const std::string& note : layer.notes)
    if (std::find(into.notes.begin(), into.notes.end(), note) == into.notes.end()) into.notes.push_back(note);
  into.nanPixels += layer.nanPixels;
}

// The exports' extras, over the shaded image.
void drawOverlays(RenderRun& run, const RenderSettings& s) {
  if (!run.camera) return;
  const Canvas canvas{run.rgba, run.hits.width, run.hits.height};
  if (s.colour.bar && run.colourRange) drawColourBar(canvas, run.colourMapUsed, *run.colourRange);
  if (s.orientationMarker)
    drawOrientationMarker(canvas, *run.camera, run.patient ? std::optional<PatientFrame>(run.patient->frame) : std::nullopt);
}

}  // namespace

RenderRun renderScene(Scene scene, const RenderSettings& s, gpu::Context* sharedContext) {
  if (s.backend != "gpu" && s.backend != "cpu")
    throw UsageError("unknown backend '" + s.backend + "' (expected gpu or cpu)");
  const ColourSource colours = loadColourSource(s);
  if (s.surfaces.empty()) return renderSurface(std::move(scene), s, sharedContext, colours);
  if (scene.kind() != SceneKind::Volume)
    throw UsageError(std::string("--surface draws iso-surfaces of volumes; this is a ") + sceneKindName(scene.kind()) + " scene");
  if (s.gradientThreshold) throw UsageError("--surface gives iso-values: it cannot be combined with --gradient");
  std::unique_ptr<gpu::Context> own;
  if (!sharedContext && s.backend == "gpu") own = gpu::createHeadlessContext(s.gl);
  gpu::Context* context = sharedContext ? sharedContext : own.get();
  std::vector<RenderRun> layers;
  for (std::size_t i = 0; i < s.surfaces.size(); ++i) {
    RenderSettings one = s;
    one.surfaces.clear();
    one.iso = s.surfaces[i].iso;
    one.shading.baseColour = s.surfaces[i].colour;
    // Each layer prepares its own fields and occupancy (they depend on the iso-value).
    layers.push_back(renderSurface(i + 1 < s.surfaces.size() ? scene : std::move(scene), one, context, colours));
  }
  std::vector<SurfaceImage> images;
  for (std::size_t i = 0; i < layers.size(); ++i) images.push_back({&layers[i].hits, &layers[i].rgba, s.surfaces[i].opacity});
  Composite composite = compositeSurfaces(images, *layers[0].camera, kBackground);
  RenderRun run = std::move(layers[0]);
  for (std::size_t i = 0; i < s.surfaces.size(); ++i) {
    const RenderRun& layer = i == 0 ? run : layers[i];
    run.surfaces.push_back({s.surfaces[i], layer.hitPixels, layer.timingsMs.count("total") ? layer.timingsMs.at("total") : 0.0,
                            layer.timingsMs.count("extract") ? layer.timingsMs.at("extract") : 0.0});
  }
  for (std::size_t i = 1; i < layers.size(); ++i) mergeLayer(run, layers[i]);
  run.hits = std::move(composite.front);
  run.rgba = std::move(composite.rgba);
  run.hitPixels = run.hits.hitCount();
  run.error.reset();  // the truth describes one surface, not the composite
  return run;
}

RenderRun renderGrid(Grid grid, const RenderSettings& s, gpu::Context* context) {
  return renderScene(Scene::volume(std::move(grid)), s, context);
}

double renderBytesPerVoxel(const RenderSettings& s) {
  // The cell scheme's fits: 48 bytes per crossing cell and 4 per cell of a brick holding one (the
  // demo: 4.6 % of the cells cross, 3.2 bytes a voxel in all).
  const bool cells = (s.method.empty() || s.method == "pss" || s.method == "predictor") && s.pss.scheme == PssScheme::Cells &&
                     !s.gradientThreshold;
  // The cell scheme and the ray caster upload values only (gpu/volume_textures.h); the texels are
  // encoded and uploaded a slab of slices at a time (no staging copy of the volume).
  const double texture = double(gpu::VolumeTexture::texelBytes(
      s.precision, cells || s.method == "raycast" ? gpu::TextureLayout::ValueOnly : gpu::TextureLayout::ValueAndGradient));
  // An iso-surface keeps its gradient near the surface only, checked once the occupancy is known
  // (prepareVolume); a gradient surface holds it for every voxel.
  const double gradient = s.gradientThreshold ? 12 : 0;
  double bytes = 4 /* grid */ + gradient + texture;
  if (s.smooth) bytes += 4;
  if (s.surfaces.size() > 1) bytes += 4;  // the loaded grid is kept for the next surface while one is prepared
  if (s.method == "mesh") bytes += 8;  // OpenVDB's copy of the grid for volumeToMesh
  if (s.backend == "cpu") bytes = 4 + gradient + (s.smooth ? 4 : 0) + (s.surfaces.size() > 1 ? 4 : 0);
  return bytes + (cells ? 4 : 0);
}

double renderBytesPerPoint(const RenderSettings& s) {
  const double cloud = 12 + 12 + 4;  // position, normal, value
  // The point PSS's model (core/point_pss.h): sorted points, input index, three vec4 of quadric
  // and about 8 ball entries of 16 bytes; the GPU holds the points, entries and quadrics again.
  const double pss = s.method == "pss" ? 16 + 4 + 48 + 8 * 16 + (s.backend == "cpu" ? 0 : 16 + 48 + 8 * 16) : 0;
  return (s.backend == "cpu" ? cloud : cloud + 24) + pss;  // + the GPU's copies of positions and normals
}

RenderRun runRender(const RenderSettings& s) {
  if (s.colour.bar && s.shading.colourMap != ColourMap::Value && !isSlimCurvatureMap(s.shading.colourMap))
    throw UsageError("--colour-bar applies to --colour value, mean, gaussian and kmax");
  if (!s.output.empty() && !isSupportedImagePath(s.output))
    throw UsageError(s.output + ": unsupported image type (use .png or .exr)");
  if (!s.method.empty() && !findMethod(s.method)) (void)resolveMethod(s.method, SceneKind::Volume);  // names the methods
  if (!s.output.empty()) requireWritableTarget(s.output);  // before the work, not after it
  if (!s.report.empty()) requireWritableTarget(s.report);
  auto t0 = Clock::now();
  LoadOptions load = s.load;
  load.bytesPerVoxel = renderBytesPerVoxel(s);
  Scene scene = loadScene(s.input, load, renderBytesPerPoint(s));
  double loadMs = msSince(t0);
  RenderRun run = renderScene(std::move(scene), s);
  run.timingsMs["load"] = loadMs;
  run.timingsMs["total"] += loadMs;
  drawOverlays(run, s);
  if (!s.output.empty()) writeImage(s.output, run.rgba, run.hits, *run.camera, run.patient ? &run.patient->frame : nullptr);
  if (!s.report.empty()) writeFileAtomically(s.report, renderReportJson(s, run));
  return run;
}

}  // namespace isopoint
