// `isopoint render`: scene -> preparation (fields, occupancy) -> method (from the registry) ->
// frame (gpu::Renderer) -> shading -> image and report.
#pragma once

#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "app/method_registry.h"
#include "core/camera.h"
#include "core/colour_maps.h"
#include "core/compositing.h"
#include "core/fields.h"
#include "core/metrics.h"
#include "core/noise.h"
#include "core/occupancy.h"
#include "core/patch_sampling.h"
#include "core/patient_space.h"
#include "core/pss.h"
#include "core/raycast.h"
#include "core/ray_extract.h"
#include "core/scene.h"
#include "core/shading.h"
#include "gpu/context.h"
#include "gpu/scene_method.h"
#include "gpu/volume_textures.h"
#include "core/slim_fit.h"
#include "core/slim_lod.h"
#include "volumes/load.h"

namespace isopoint {

/// The embedded demo input.
inline constexpr const char* kDemoInput = "synthetic:phantom";
/// The spline mode's embedded default (`render --method spline` with no input): the Utah teapot.
inline constexpr const char* kPatchDemoInput = "synthetic-patches:teapot";

/// --colour value | labels: where the values come from and how they map to colours.
struct ColourSettings {
  std::string volume;       ///< --colour-volume FILE: a second volume sampled in world space (empty: the rendered one)
  ColourMapName map = ColourMapName::Viridis;  ///< --colour-map
  std::optional<glm::dvec2> range;             ///< --colour-range LO,HI (default: the sampled volume's value range)
  std::string labelTable;   ///< --label-table FILE (FreeSurfer / Slicer colour table); empty: the default palette
  double depth = 0;         ///< --colour-depth MM: the value that far behind the surface along the ray
  bool bar = false;         ///< --colour-bar: the map and its range drawn into the exported image
};

/// Whether the cell fits see a smoothed copy of the volume (`--fit-smooth`).
enum class FitSmooth { Auto, On, Off };

/// Noise (a fraction of the value range, core/noise.h) from which `--fit-smooth auto` smooths the
/// fits' volume: where the hard-case suite measured the smoothed fits better (README).
inline constexpr double kFitSmoothNoiseFraction = 0.015;
/// Profile sharpness (core/noise.h profileSharpness) from which `--fit-smooth auto` smooths the
/// fits' volume on clean data too: a step about 0.35 voxel wide or sharper along the lattice (the
/// hard cases' blur 0.1 and 0.3 spheres read 0.95 and 0.66, the 3:1 and 5:1 tori 0.63 and 0.69, the
/// synthetic shapes at blur 1 0.40, the phantom 0.43, the MRIs 0.53-0.54, headsq's bone 0.50).
inline constexpr double kFitSmoothSharpness = 0.6;
/// Binomial passes of the fits' volume at an estimated noise (fraction of the range): one, two
/// from kFitSmoothTwoPassFraction on voxels under 2 : 1 (the hard cases: at noise 0.10 two passes
/// won on the sphere and the torus, at 0.05 they split; on 3 : 1 and 5 : 1 voxels, where a pass
/// across the slices already reaches half a slice, two lost: the 5:1 torus at 0.10, 0.74 voxel
/// against 0.49).
inline constexpr double kFitSmoothTwoPassFraction = 0.07;
/// The neighbourhood radius the smoothed fits take on voxels under 2 : 1 unless --radius is given.
inline constexpr int kFitSmoothRadius = 4;
[[nodiscard]] inline int fitSmoothPasses(double noiseFraction, const glm::dvec3& spacing) {
  return noiseFraction >= kFitSmoothTwoPassFraction && !spacingIsAnisotropic(spacing) ? 2 : 1;
}

/// Everything `isopoint render` is told.
/// Where the cell scheme's normals come from (RenderSettings::normals).
enum class NormalSource { Auto, Fit, Gradient };

struct RenderSettings {
  std::string input = kDemoInput;
  LoadOptions load;
  std::optional<double> iso;                ///< --iso V (absolute units)
  std::optional<double> gradientThreshold;  ///< --gradient T (on |grad f|^2 / max^2)
  /// --method: a registry name; empty: the scene kind's default (volume pss, points points).
  std::string method;
  PssParams pss;  ///< pss.method follows `method` (predictor or pss)
  /// --window auto (the default): pss.window is chosen from the estimated noise, box from
  /// kBoxWindowNoiseFraction of the value range, else smooth (README, "Beyond the paper").
  bool autoWindow = true;
  bool autoRadius = true;  ///< no --radius given: the smoothed fits may widen it (kFitSmoothRadius)
  RaycastParams raycastParams;
  bool smooth = false;        ///< --smooth: 3x3x3 binomial pre-filter of the volume
  /// --fit-smooth: the cell scheme's fits made on the binomial-smoothed volume with the shrink
  /// corrected (README "Beyond the paper"); auto: from kFitSmoothNoiseFraction of estimated noise.
  FitSmooth fitSmooth = FitSmooth::Auto;
  /// --normals: the cell scheme's normals from the fits' blend or from the volume's gradient at
  /// the hit; auto: the gradient on voxels of 2 : 1 or more whose noise does not smooth the fits.
  NormalSource normals = NormalSource::Auto;
  /// --silhouette: rays without a trilinear crossing try the fits' surface (fits), or not
  /// (trilinear); auto: fits on voxels of 2 : 1 or more (README "Hard cases").
  enum class Silhouette { Auto, Fits, Trilinear } silhouette = Silhouette::Auto;
  double pointRadius = 1.5;   ///< --point-radius: splat radius in mean point spacings
  SlimFitParams slim;         ///< --degree, --t-err: the SLIM fit of --method slim
  int slimSlabs = 0;          ///< --slabs: the SLIM build's slabs (0: from the memory budget)
  bool slimCrests = false;    ///< --ridges: crest lines of the SLIM's blended curvature (core/slim_crests.h)
  double crestThreshold = 0;  ///< --ridge-threshold (1/mm; 0: slimCrestThreshold)
  double slimLod = kSlimLodPixels;  ///< --lod: a SLIM cover stands for its subtree below this projected radius (px)
  double pointH = 2.0;        ///< --point-h: the point PSS's smoothing length in mean point spacings
  int pointIterations = 2;    ///< --point-iterations: the point PSS's projections per ray
  bool shadows = false;       ///< --shadows: the point PSS traces a shadow ray from every hit
  bool reflect = false;       ///< --reflect: the point PSS traces a mirror ray from every hit
  double reflectivity = kDefaultReflectivity;  ///< --reflectivity: the mirror's share (shadingFor)
  bool pointPasses = false;   ///< --point-pss passes: the paper's multi-pass GL version (else the grid's one pass)
  std::uint64_t budget = 90000;  ///< --budget: spline points per frame (paper 000's C)
  double d0 = 0;              ///< --d0: the pre-sampling's largest covering radius (0: defaultD0 of the set)
  int pointSizeOffset = 0;    ///< --point-size-offset: spline points drawn at d + K (the hole test's d - 1)
  SampleMetric presampleMetric = SampleMetric::Local;  ///< --presample-metric: the pre-sampling's Delaunay criterion
  bool roundPoints = false;     ///< --point-shape round: spline points as discs of diameter d (default square, the paper's)
  bool uniformSampling = false;  ///< --spline-sampling uniform: the baseline of equal (u, v) grids per patch
  int tessellateSteps = 0;    ///< --tessellate-steps: the tessellation's grid per patch and direction (0: tessellationSteps)
  ShadingOptions shading;     ///< --light, --colour (curvatureScale is set from the scene: 4 length units)
  ColourSettings colour;      ///< --colour value / labels
  std::vector<SurfaceLayer> surfaces;  ///< --surface (repeatable); empty: the one surface of --iso / --gradient
  bool orientationMarker = false;      ///< --orientation-marker: R/A/S axes drawn into the exported image
  /// --range LO,HI: the contrast kappa and tau are fractions of (default: the input's nominal
  /// range; files: their finite min and max).
  std::optional<glm::dvec2> valueRange;
  std::string backend = "gpu";  ///< gpu | cpu
  gpu::ContextKind gl = gpu::ContextKind::OSMesa;
  gpu::TexturePrecision precision = gpu::TexturePrecision::F16;  // errors as f32 to 4 digits (README)
  int width = 512, height = 512;
  CameraSpec camera;
  /// --space patient (the default): volumes whose file names a patient space are drawn by their
  /// direction matrix, and the EXR's P and N and the report's positions are patient RAS mm; index:
  /// the grid's axes with the spacing, directions ignored.
  bool patientSpace = true;
  /// --axes CODE: the patient direction of each index axis ("LPI"), in place of the file's
  /// directions (for inputs that name none, or name them wrongly); the origin is kept.
  std::string axesCode;
  std::string output;        ///< .png or .exr; empty: no image
  std::string report;        ///< .json; empty: no report
  bool countFragments = true;
  int frames = 1;            ///< GPU: >1 renders a warm-up frame, then reports medians of frames - 1
  bool progress = false;     ///< progress on stderr after one second (the CLI sets it when stderr is a terminal)
};

/// What the spline method chose and how close it came (the report's "spline" block).
struct SplineStats {
  std::uint64_t patches = 0, samples = 0, pointsDrawn = 0, budget = 0;
  int pointSizeMin = 0, pointSizeMax = 0;
  bool budgetMet = true;                 ///< false: even the largest point size needed more (prefixes cut)
  std::uint64_t patchesShortOfD0 = 0;    ///< patches whose pre-sampling ran out of domain grid before d0
  double d0 = 0, selectMs = 0;
  double boundMeanPx = 0, boundMaxPx = 0;  ///< the drawn prefixes' covering radii in pixels
  /// Measured against the dense tessellation drawn with the same camera (core/metrics.h).
  double screenErrorMeanPx = 0, screenErrorMaxPx = 0, referenceCoverage = 0;
  std::uint64_t referenceHoles = 0;      ///< reference pixels left empty or seen through
  std::uint64_t referenceSeeThrough = 0; ///< of those, where a farther surface shows through a gap
};

/// One surface of a composite (the report's "surfaces" list).
struct SurfaceRun {
  SurfaceLayer layer;
  std::size_t hitPixels = 0;   ///< the surface's own hits, before compositing
  double totalMs = 0, extractMs = 0;
};

/// What one render produced and measured.
struct RenderRun {
  HitImage hits;
  std::vector<std::uint8_t> rgba;
  std::string method;                       ///< the registry name that rendered
  SceneKind sceneKind = SceneKind::Volume;
  gpu::Counters counters;                   ///< the method's counts (empty when not counted)
  bool counted = false;                     ///< whether counters hold a counted frame
  std::map<std::string, double> timingsMs;  ///< load, fields, upload, compile, prepare, extract, shade, total; count
  PssParams pss;                            ///< the parameters used, the window resolved
  double noiseEstimate = 0;                 ///< estimated noise deviation, value units (core/noise.h)
  double noiseDifferences = 0;              ///< the same from neighbour differences (white noise: equal; core/noise.h)
  double sharpness = 0;                     ///< iso-surfaces: profileSharpness (core/noise.h)
  bool fitSmoothed = false;                 ///< the cell fits were made on the smoothed volume (--fit-smooth)
  SurfaceSpec surface;
  glm::dvec2 valueRange{0.0, 1.0};       ///< the contrast kappa and tau were scaled with
  std::optional<ImageError> error;          ///< for inputs with analytic truth
  std::size_t nanPixels = 0, hitPixels = 0, nonFiniteVoxels = 0;
  std::size_t bricks = 0, occupiedBricks = 0;
  std::size_t voxels = 0;        ///< of the volume rendered (0 for other scenes)
  std::size_t cellFitBytes = 0;  ///< the cell scheme's table (core/cell_fits.h), 0 without one
  std::size_t pointModelBytes = 0, pointModelPoints = 0;  ///< the point PSS's grid and quadrics (core/point_pss.h)
  std::optional<glm::dvec2> curvatureMeans;  ///< methods that blend curvature (slim): mean H and K over the hits
  std::size_t gradientBytes = 0; ///< the CPU gradient field held
  std::size_t fitSourceBytes = 0; ///< --fit-smooth: the smoothed copy and its gradient
  double gradientStored = 0;     ///< fraction of the voxels whose gradient is held (1: dense)
  int slices = 0;
  std::size_t meshTriangles = 0;
  glm::ivec3 dims{0};                       ///< volumes
  glm::dvec3 spacing{1.0};                  ///< volumes
  std::size_t points = 0;                   ///< point clouds
  double pointSpacing = 0;                  ///< point clouds: mean nearest-neighbour distance (mm)
  bool normals = false;                     ///< point clouds: whether the points carry normals
  std::string renderer;                     ///< GL_RENDERER or "cpu"
  std::vector<std::string> notes;           ///< messages for the user (e.g. iso outside the range)
  std::optional<Camera> camera;
  CameraSpec cameraSpec;                    ///< the view resolved and the distance fitted (the report's)
  std::optional<PatientPlacement> patient;  ///< volumes drawn in patient space
  std::vector<SurfaceRun> surfaces;         ///< --surface: each layer of the composite
  std::optional<glm::dvec2> colourRange;    ///< --colour value or a SLIM curvature map: the range the map spans
  ColourMapName colourMapUsed = ColourMapName::Viridis;  ///< the map of --colour value or of a curvature map (coolwarm)
  std::shared_ptr<const SlimModel> slimModel;  ///< --method slim: the model drawn (for its curvature maps)
  std::optional<SplineStats> spline;        ///< --method spline
  /// --ridges: the threshold used and the crest pixels drawn (the report's "crests" block).
  struct Crests {
    double threshold = 0;
    std::size_t ridges = 0, ravines = 0;
  };
  std::optional<Crests> crests;
  std::size_t patches = 0;                  ///< patch sets
  /// A counter by name, 0 when the method has none of that name.
  [[nodiscard]] std::uint64_t counter(const std::string& name) const;
};

/// The iso-value used when none is given: the grid's suggestion, else Otsu's threshold.
[[nodiscard]] double defaultIso(const Grid& grid);

/// A grid made ready for extraction exactly as `render` does it: NaN/Inf replaced, the value range
/// and surface chosen, the window resolved from the noise, the optional smoothing, the brick
/// occupancy and the Sobel gradient (near the surface for an iso-surface, dense for a gradient
/// surface: core/fields.h).
struct PreparedVolume {
  Grid grid;
  GradientField gradient;
  double maxGradient = 0;
  std::unique_ptr<BrickOccupancy> occupancy;
  SurfaceSpec surface;
  /// --fit-smooth: the binomial-smoothed copy the cell scheme fits (its own near-surface gradient);
  /// the raw grid still seeds every ray and gives the fallback.
  struct FitSource {
    Grid grid;
    GradientField gradient;
    double maxGradient = 0;
    std::unique_ptr<BrickOccupancy> occupancy;
    int passes = 1;  ///< binomial passes (variances add: passes x kBinomialVariance voxels^2)
  };
  std::unique_ptr<FitSource> fitSource;
  /// Set by a render that makes one GL method and then only draws (`render`, not the viewer): the
  /// method releases the host gradients once its CPU work is done, before the texture upload that
  /// is the render's memory peak (the texture computes the gradient again, bit for bit).
  bool hostGradientsDisposable = false;
  /// Releases the gradients (GradientField::release) when hostGradientsDisposable is set, and the
  /// smoothed copy's values when hostValuesDisposable is.
  void releaseDisposableGradients();
  /// Set with hostGradientsDisposable where nothing after the method reads the grid's values (no
  /// --colour value or labels of the scene's own volume): the texture upload gives them back slab
  /// by slab (uploadVolume()) and the grid keeps only its geometry, so the upload's peak does not
  /// hold the grid and the texture whole.
  bool hostValuesDisposable = false;
  /// Empties grid.values when hostValuesDisposable is set (after the upload gave them back).
  void releaseDisposableValues();
  [[nodiscard]] PssVolume volume() const { return {grid, gradient, maxGradient, surface}; }
  /// volume(), marked for an upload that gives the values back when they are disposable.
  [[nodiscard]] PssVolume uploadVolume() const {
    PssVolume v = volume();
    v.uploadGivesBackValues = hostValuesDisposable;
    return v;
  }
  /// What the cell fits are made from: the smoothed copy with its filter's variance, else volume().
  [[nodiscard]] PssVolume fitVolume() const;
};

/// A scene made ready for its methods. The viewer keeps one per surface and renders many frames.
struct PreparedScene {
  SceneKind kind = SceneKind::Volume;
  std::unique_ptr<PreparedVolume> volume;     ///< volume scenes
  std::shared_ptr<const PointCloud> cloud;    ///< point scenes
  std::shared_ptr<const SlimModel> slim;      ///< SLIM scenes (a .slim file)
  std::shared_ptr<const PatchSet> patches;    ///< patch-set scenes
  double pointSpacing = 0;                    ///< point scenes: mean nearest-neighbour distance (mm)
  Bounds bounds;                              ///< what the camera frames
  std::shared_ptr<const Shape> truth;         ///< analytic truth, or null
  double lengthUnit = 1.0;                    ///< error metrics' length unit (Scene::lengthUnit)
  std::optional<PatientFrame> patient;        ///< volumes in patient space: scene axes -> RAS mm
  /// The box inside which the truth's ray crossings count for coverage.
  [[nodiscard]] Bounds truthBox() const;
  /// A camera framing the scene: the view resolved for its patient space (resolveView), in the
  /// patient frame's axes when it has one.
  [[nodiscard]] Camera camera(const CameraSpec& spec, int width, int height) const;
  /// The spec camera() draws: the view resolved, the fitted distance filled in.
  [[nodiscard]] CameraSpec resolvedSpec(const CameraSpec& spec, int width, int height) const;
};

/// Prepares a scene for settings.method (resolved from the registry): fills run's surface, value
/// range, parameters, notes and the "fields" time. Throws UsageError for settings the method
/// cannot honour.
[[nodiscard]] std::unique_ptr<PreparedScene> prepareScene(Scene scene, const RenderSettings& settings, RenderRun& run);

/// The GPU method the settings ask for, uploaded (the context must be current).
[[nodiscard]] std::unique_ptr<gpu::SceneMethod> makeSceneMethod(const PreparedScene& prepared,
                                                               const RenderSettings& settings, RenderRun& run);

/// Renders an already loaded scene (the load time is the caller's). Throws on GL or shader errors.
[[nodiscard]] RenderRun renderScene(Scene scene, const RenderSettings& settings, gpu::Context* context = nullptr);
/// renderScene of a volume.
[[nodiscard]] RenderRun renderGrid(Grid grid, const RenderSettings& settings, gpu::Context* context = nullptr);

/// Bytes the render holds per voxel of the grid: the grid, its Sobel gradient, the staging copy
/// and the RGBA texture at the chosen precision (OSMesa keeps textures in host memory), a smoothed
/// copy with --smooth; the memory budget is checked against it before the volume is read.
[[nodiscard]] double renderBytesPerVoxel(const RenderSettings& settings);
/// Bytes the render holds per point: positions and normals, and their GPU copies.
[[nodiscard]] double renderBytesPerPoint(const RenderSettings& settings);

/// Loads settings.input, renders, writes settings.output and settings.report. Throws
/// VolumeError / std::runtime_error with the file and the reason, UsageError for bad requests.
RenderRun runRender(const RenderSettings& settings);

/// The report as JSON text.
[[nodiscard]] std::string renderReportJson(const RenderSettings& settings, const RenderRun& run);

/// The settings' shading with the curvature scale of the scene (4 of its length units).
[[nodiscard]] ShadingOptions shadingFor(const RenderSettings& settings, const PreparedScene& scene);

/// The tessellation's steps per patch and direction when none are asked for: 32, fewer for sets of
/// many patches so that the mesh stays near a million triangles.
[[nodiscard]] int tessellationSteps(std::size_t patches);

/// What --colour value / labels read besides the scene: a second volume (placed in patient space
/// like the scene) and a label table; empty for other colour maps. Throws VolumeError naming the
/// file, UsageError for options that do not apply.
struct ColourSource {
  std::optional<Grid> grid;
  std::optional<PatientFrame> frame;
  std::optional<LabelPalette> palette;
};
[[nodiscard]] ColourSource loadColourSource(const RenderSettings& settings);

/// The hits shaded in their value's or label's colour (settings.colour, the shading's light);
/// `rangeUsed`, when given, receives the value range the map spanned.
[[nodiscard]] std::vector<std::uint8_t> shadeByValue(const HitImage& hits, const Camera& camera, const PreparedScene& scene,
                                                     const RenderSettings& settings, const ColourSource& source,
                                                     std::optional<glm::dvec2>* rangeUsed = nullptr);

/// Whether the colour map is one of SLIM's blended curvatures (--colour mean, gaussian, kmax).
[[nodiscard]] bool isSlimCurvatureMap(ColourMap map);
/// The hits shaded by the model's blended curvature at each pixel's ray through coolwarm (convex
/// red, concave blue), over settings.colour.range or +-the 98th percentile of |curvature|.
[[nodiscard]] std::vector<std::uint8_t> shadeBySlimCurvature(const HitImage& hits, const Camera& camera, const SlimModel& model,
                                                             const PreparedScene& scene, const RenderSettings& settings,
                                                             std::optional<glm::dvec2>* rangeUsed = nullptr);

/// The registry name the settings render a scene kind with.
[[nodiscard]] std::string methodName(const RenderSettings& settings, SceneKind kind = SceneKind::Volume);

}  // namespace isopoint
