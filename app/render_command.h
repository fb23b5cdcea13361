// `isopoint render`: volume -> fields -> upload -> slice passes -> shading -> image and report.
#pragma once

#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "core/camera.h"
#include "core/fields.h"
#include "core/metrics.h"
#include "core/pss.h"
#include "core/raycast.h"
#include "core/ray_extract.h"
#include "core/shading.h"
#include "core/occupancy.h"
#include "gpu/context.h"
#include "gpu/extraction_method.h"
#include "gpu/volume_textures.h"
#include "volumes/load.h"

namespace isopoint {

/// The embedded demo input.
inline constexpr const char* kDemoInput = "synthetic:phantom";

/// Everything `isopoint render` is told.
struct RenderSettings {
  std::string input = kDemoInput;
  LoadOptions load;
  std::optional<double> iso;                ///< --iso V (absolute units)
  std::optional<double> gradientThreshold;  ///< --gradient T (on |grad f|^2 / max^2)
  PssParams pss;
  /// --window auto (the default): pss.window is chosen from the estimated noise, box from
  /// kBoxWindowNoiseFraction of the value range, else smooth (README, "Beyond the paper").
  bool autoWindow = true;
  bool raycast = false;       ///< --method raycast: the baseline instead of the PSS
  bool mesh = false;          ///< --method mesh: OpenVDB volumeToMesh drawn by GL
  RaycastParams raycastParams;
  bool smooth = false;        ///< --smooth: 3x3x3 binomial pre-filter of the volume
  ShadingOptions shading;     ///< --light, --colour (curvatureScale is set from the grid: 4 voxels)
  /// --range LO,HI: the contrast kappa and tau are fractions of (default: the input's nominal
  /// range; files: their finite min and max).
  std::optional<glm::dvec2> valueRange;
  std::string backend = "gpu";  ///< gpu | cpu
  gpu::ContextKind gl = gpu::ContextKind::OSMesa;
  gpu::TexturePrecision precision = gpu::TexturePrecision::F32;
  int width = 512, height = 512;
  CameraSpec camera;
  std::string output;        ///< .png or .exr; empty: no image
  std::string report;        ///< .json; empty: no report
  bool countFragments = true;
  int frames = 1;            ///< GPU: >1 renders a warm-up frame, then reports medians of frames - 1
  bool progress = false;     ///< progress on stderr after one second (the CLI sets it when stderr is a terminal)
};

/// What one render produced and measured.
struct RenderRun {
  HitImage hits;
  std::vector<std::uint8_t> rgba;
  ExtractStats stats;
  std::map<std::string, double> timingsMs;  ///< load, fields, upload, compile, extract, shade, total; count
  PssParams pss;                            ///< the parameters used, the window resolved
  double noiseEstimate = 0;                 ///< estimated noise deviation, value units (core/noise.h)
  SurfaceSpec surface;
  glm::dvec2 valueRange{0.0, 1.0};       ///< the contrast kappa and tau were scaled with
  std::optional<ImageError> error;          ///< for inputs with analytic truth
  std::size_t nanPixels = 0, hitPixels = 0, nonFiniteVoxels = 0;
  std::size_t bricks = 0, occupiedBricks = 0;
  int slices = 0;
  std::size_t meshTriangles = 0;
  glm::ivec3 dims{0};
  glm::dvec3 spacing{1.0};
  std::string renderer;                     ///< GL_RENDERER or "cpu"
  std::vector<std::string> notes;           ///< messages for the user (e.g. iso outside the range)
  std::optional<Camera> camera;
};

/// The iso-value used when none is given: the grid's suggestion, else Otsu's threshold of its
/// 256-bin histogram (separates air from tissue on CT).
[[nodiscard]] double defaultIso(const Grid& grid);

/// A grid made ready for extraction exactly as `render` does it: NaN/Inf replaced, the value range
/// and surface chosen, the window resolved from the noise, the optional smoothing, the Sobel
/// gradient and the brick occupancy. The viewer keeps one per surface and renders many frames.
struct PreparedVolume {
  Grid grid;
  std::vector<glm::vec3> gradient;
  double maxGradient = 0;
  std::unique_ptr<BrickOccupancy> occupancy;
  [[nodiscard]] PssVolume volume(const SurfaceSpec& surface) const { return {grid, gradient, maxGradient, surface}; }
};

/// Fills run's surface, value range, parameters, notes and the "fields" time; throws
/// std::invalid_argument for settings the method cannot honour.
[[nodiscard]] std::unique_ptr<PreparedVolume> prepareVolume(Grid grid, const RenderSettings& settings, RenderRun& run);

/// The GPU extraction method the settings ask for (pss, predictor, raycast or mesh), uploaded;
/// run's "mesh" time and triangle count are filled for the mesh.
[[nodiscard]] std::unique_ptr<gpu::ExtractionMethod> makeExtractionMethod(gpu::Context& context,
                                                                          const PreparedVolume& prepared,
                                                                          const RenderSettings& settings, RenderRun& run);

/// Renders an already loaded grid (the load time is the caller's). Throws on GL or shader errors.
[[nodiscard]] RenderRun renderGrid(Grid grid, const RenderSettings& settings, gpu::Context* context = nullptr);

/// Bytes the render holds per voxel of the grid: the grid, its Sobel gradient, the staging copy
/// and the RGBA texture at the chosen precision (OSMesa keeps textures in host memory), a smoothed
/// copy with --smooth; the memory budget is checked against it before the volume is read.
[[nodiscard]] double renderBytesPerVoxel(const RenderSettings& settings);

/// Loads settings.input, renders, writes settings.output and settings.report. Throws
/// VolumeError / std::runtime_error with the file and the reason.
RenderRun runRender(const RenderSettings& settings);

/// The report as JSON text.
[[nodiscard]] std::string renderReportJson(const RenderSettings& settings, const RenderRun& run);

/// The settings' shading with the curvature scale of the grid (4 voxels of its smallest spacing).
[[nodiscard]] ShadingOptions shadingFor(const RenderSettings& settings, const Grid& grid);

/// predictor | pss | raycast
[[nodiscard]] const char* methodName(const RenderSettings& settings);

}  // namespace isopoint
