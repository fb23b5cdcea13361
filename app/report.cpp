#include "app/json.h"

#include <sys/resource.h>

#include <cmath>
#include <cstdio>

#include "app/render_command.h"
#include "gpu/program.h"

namespace isopoint {

std::string renderReportJson(const RenderSettings& s, const RenderRun& run) {
  JsonWriter j;
  j.beginObject();
  j.value("input", s.input);
  j.value("method", run.method);
  j.value("scene", sceneKindName(run.sceneKind));
  j.value("smooth", s.smooth);
  j.value("backend", s.backend);
  j.value("gl_renderer", run.renderer);
  j.value("shaders", gpu::shareDirectory() + "/shaders");
  j.value("precision", gpu::precisionName(s.precision));
  j.value("width", s.width).value("height", s.height);
  if (run.sceneKind == SceneKind::Volume) {
    j.beginArray("dims");
    for (int a = 0; a < 3; ++a) j.value("", run.dims[a]);
    j.endArray();
    j.beginArray("spacing");
    for (int a = 0; a < 3; ++a) j.value("", run.spacing[a]);
    j.endArray();
  } else if (run.sceneKind == SceneKind::Patches) {
    j.value("patches", std::uint64_t(run.patches));
  } else {
    j.value("points", std::uint64_t(run.points)).value("normals", run.normals).value("point_spacing", run.pointSpacing);
    j.value("point_radius", s.pointRadius * run.pointSpacing);
  }
  j.beginObject("surface");
  j.value("kind", run.surface.kind == SurfaceKind::Iso ? "iso" : "gradient");
  if (run.surface.kind == SurfaceKind::Iso) j.value("iso", run.surface.iso);
  j.value("threshold", run.surface.threshold);
  j.beginArray("range");
  j.value("", run.valueRange.x).value("", run.valueRange.y);
  j.endArray();
  j.endObject();
  j.beginObject("parameters");
  j.value("h", run.pss.h).value("k", run.pss.k).value("epsilon", run.pss.epsilon).value("kappa", run.pss.kappa);
  j.value("tau", run.pss.tau).value("a1", run.pss.a1).value("radius", run.pss.radius);
  j.value("corrector_iterations", run.method == "predictor" ? 0 : run.pss.correctorIterations);
  j.value("guard", run.pss.guard);
  j.value("raycast_step", s.raycastParams.step);
  j.value("band", run.pss.band);
  j.value("fit_points", fitPointsName(run.pss.fitPoints));
  j.value("crossing_error", run.pss.crossingError);
  j.value("crossing_order", run.pss.crossingOrder);
  j.value("scheme", run.pss.scheme == PssScheme::Cells ? "cells" : "slices");
  j.value("polish", run.pss.polish);
  j.value("fallback", run.pss.fallback);
  j.value("length_unit", run.pss.lengthUnit == PssParams::LengthUnit::MaxSpacing ? "max" : run.pss.lengthUnit == PssParams::LengthUnit::MeanSpacing ? "mean" : "min");
  j.value("window", run.pss.window == NeighbourWindow::Smooth ? "smooth" : "box");
  j.value("window_auto", s.autoWindow);
  j.value("noise_estimate", run.noiseEstimate / (run.valueRange.y - run.valueRange.x));
  j.value("noise_estimate_differences", run.noiseDifferences / (run.valueRange.y - run.valueRange.x));
  j.value("profile_sharpness", run.sharpness);
  j.value("fit_smoothed", run.fitSmoothed);
  j.value("normals", run.pss.gradientNormals ? "gradient" : "fit");
  j.value("silhouette", run.pss.fitSilhouettes ? "fits" : "trilinear");
  j.endObject();
  j.beginObject("camera");
  const CameraSpec& cam = run.cameraSpec;
  j.value("view", viewPresetName(cam.view));
  j.value("azimuth", cam.azimuthDeg).value("elevation", cam.elevationDeg).value("distance", cam.distance);
  j.value("distance_fitted", s.camera.fitDistance);
  j.value("fov", cam.fovDeg).value("ortho", cam.ortho);
  j.value("space", run.patient ? "patient" : "scene");
  if (run.camera) {
    // Positions in the space the EXR's P channels use (patient RAS mm when placed).
    glm::dvec3 eye = run.camera->eye(), forward = run.camera->forward(), up = run.camera->up();
    if (run.patient) eye = run.patient->frame.point(eye), forward = run.patient->frame.direction(forward), up = run.patient->frame.direction(up);
    j.beginArray("eye").value("", eye.x).value("", eye.y).value("", eye.z).endArray();
    j.beginArray("forward").value("", forward.x).value("", forward.y).value("", forward.z).endArray();
    j.beginArray("up").value("", up.x).value("", up.y).value("", up.z).endArray();
  }
  j.endObject();
  j.beginObject("timings_ms");
  for (const char* k : {"load", "fields", "mesh", "build", "build_samples", "upload", "compile", "prepare", "extract", "shade", "total", "count"}) {
    auto it = run.timingsMs.find(k);
    j.value(k, it == run.timingsMs.end() ? 0.0 : it->second);
  }
  j.endObject();
  j.beginObject("fragments");
  j.value("counted", run.counted);
  const MethodEntry* entry = findMethod(run.method);
  if (entry)
    for (const std::string& name : entry->counters) j.value(name, run.counter(name));
  j.endObject();
  if (entry && entry->pssParameters)
    j.value("projected_per_hit_pixel", run.hitPixels ? double(run.counter("projected")) / double(run.hitPixels) : 0.0);
  j.value("slices", run.slices);
  if (run.method == "mesh" || run.method == "tessellate") j.value("mesh_triangles", std::uint64_t(run.meshTriangles));
  if (run.spline) {
    const SplineStats& sp = *run.spline;
    j.beginObject("spline");
    j.value("patches", sp.patches).value("samples", sp.samples).value("budget", sp.budget).value("points_drawn", sp.pointsDrawn);
    j.value("budget_met", sp.budgetMet);
    j.value("point_size_min", sp.pointSizeMin).value("point_size_max", sp.pointSizeMax);
    j.value("d0", sp.d0).value("patches_short_of_d0", sp.patchesShortOfD0);
    j.value("select_ms", sp.selectMs);
    j.value("bound_mean_px", sp.boundMeanPx).value("bound_max_px", sp.boundMaxPx);
    j.value("screen_error_mean_px", sp.screenErrorMeanPx).value("screen_error_max_px", sp.screenErrorMaxPx);
    j.value("reference_coverage", sp.referenceCoverage).value("reference_holes", sp.referenceHoles);
    j.value("reference_see_through", sp.referenceSeeThrough);
    j.endObject();
  }
  j.beginObject("bricks");
  j.value("total", std::uint64_t(run.bricks)).value("occupied", std::uint64_t(run.occupiedBricks));
  j.endObject();
  {
    // Peak resident memory of the process so far: the whole render, temporaries included.
    rusage usage{};
    getrusage(RUSAGE_SELF, &usage);
    const double peak = double(usage.ru_maxrss) * 1024.0;
    j.beginObject("memory");
    j.value("peak_rss_bytes", std::uint64_t(peak));
    j.value("bytes_per_voxel", run.voxels ? peak / double(run.voxels) : 0.0);
    j.value("cell_fits_bytes", std::uint64_t(run.cellFitBytes));
    j.value("gradient_bytes", std::uint64_t(run.gradientBytes));
    if (run.fitSmoothed) j.value("fit_smooth_bytes", std::uint64_t(run.fitSourceBytes));
    j.value("gradient_stored_fraction", run.gradientStored);
    j.value("point_model_bytes", std::uint64_t(run.pointModelBytes));
    j.value("point_model_bytes_per_point", run.pointModelPoints ? double(run.pointModelBytes) / double(run.pointModelPoints) : 0.0);
    j.endObject();
  }
  if (run.curvatureMeans) {
    j.beginObject("curvature");
    j.value("mean_H", run.curvatureMeans->x).value("mean_K", run.curvatureMeans->y);
    j.endObject();
  }
  if (run.crests) {
    j.beginObject("crests");
    j.value("threshold", run.crests->threshold)
        .value("ridge_pixels", std::uint64_t(run.crests->ridges))
        .value("ravine_pixels", std::uint64_t(run.crests->ravines));
    j.endObject();
  }
  if (!run.surfaces.empty()) {
    j.beginArray("surfaces");
    for (const SurfaceRun& sr : run.surfaces) {
      char hex[8];
      std::snprintf(hex, sizeof hex, "#%02x%02x%02x", int(std::lround(sr.layer.colour.r * 255)), int(std::lround(sr.layer.colour.g * 255)),
                    int(std::lround(sr.layer.colour.b * 255)));
      j.beginObject().value("iso", sr.layer.iso).value("colour", std::string(hex)).value("opacity", sr.layer.opacity);
      j.value("hit_pixels", std::uint64_t(sr.hitPixels)).value("total_ms", sr.totalMs).value("extract_ms", sr.extractMs);
      j.endObject();
    }
    j.endArray();
  }
  if (s.shading.colourMap == ColourMap::Value || s.shading.colourMap == ColourMap::Labels || isSlimCurvatureMap(s.shading.colourMap)) {
    j.beginObject("colour");
    j.value("map", s.shading.colourMap == ColourMap::Labels ? "labels" : colourMapName(run.colourMapUsed));
    const ColourMap m = s.shading.colourMap;
    j.value("quantity", m == ColourMap::Value ? "value" : m == ColourMap::Labels ? "label" : m == ColourMap::MeanCurvature ? "mean_curvature"
                        : m == ColourMap::GaussianCurvature ? "gaussian_curvature" : "max_curvature");
    j.value("volume", s.colour.volume.empty() ? s.input : s.colour.volume);
    if (run.colourRange) j.beginArray("range").value("", run.colourRange->x).value("", run.colourRange->y).endArray();
    if (!s.colour.labelTable.empty()) j.value("label_table", s.colour.labelTable);
    j.value("depth_mm", s.colour.depth);
    j.endObject();
  }
  j.value("hit_pixels", std::uint64_t(run.hitPixels));
  j.value("nan_pixels", std::uint64_t(run.nanPixels));
  j.value("non_finite_voxels", std::uint64_t(run.nonFiniteVoxels));
  if (run.error) {
    const ImageError& e = *run.error;
    j.beginObject("error");
    j.value("rms_vox", e.rmsVox).value("p95_vox", e.p95Vox).value("max_vox", e.maxVox).value("bias_vox", e.biasVox);
    j.value("normal_mean_deg", e.normalMeanDeg).value("coverage", e.coverage).value("false_hit_rate", e.falseHitRate);
    j.value("truth_pixels", std::uint64_t(e.truthPixels)).value("false_hits", std::uint64_t(e.falseHits));
    j.endObject();
  }
  j.beginArray("notes");
  for (const std::string& n : run.notes) j.value("", n);
  j.endArray();
  j.endObject();
  return j.str();
}

}  // namespace isopoint
