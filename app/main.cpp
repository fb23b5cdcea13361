// The isopoint executable: subcommands over the library in app/, core/, volumes/ and gpu/.
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <iostream>

#include <CLI/CLI.hpp>

#include "app/options.h"
#include "app/bench_command.h"
#include "app/method_registry.h"
#include "app/render_command.h"
#include "app/extract_command.h"
#include "app/slim_command.h"
#include "app/view_command.h"
#include "app/volume_commands.h"

using namespace isopoint;

namespace {

// NaN and infinity pass CLI11's range checks (every comparison with NaN is false): refuse them first.
const CLI::Validator kFinite(
    [](std::string& text) -> std::string {
      char* end = nullptr;
      const double v = std::strtod(text.c_str(), &end);
      if (end == text.c_str() || *end != '\0' || !std::isfinite(v)) return "'" + text + "' is not a finite number";
      return {};
    },
    "FINITE");

constexpr const char* kInputHelp =
    "volume: file (.nrrd .nhdr .nii .nii.gz .hdr .mha .mhd .vdb, raw), a DICOM series folder, or synthetic:NAME[,k=v...]; "
    "point cloud: .ply .xyz .pwn .off or synthetic-points:SHAPE[,k=v...]; Bezier patches: .bpt, .rib, Newell's indexed "
    "format or synthetic-patches:teapot[,split=K]; a .slim model; default: the demo phantom (the teapot for --method spline|tessellate)";

// The options that say how to read an input and how much of it to keep (every command that reads one).
struct LoadText {
  std::string dims, spacing, crop, maxMemory;
};

const char* kSlabsHelp = "build the SLIM in N slabs across the longest axis, one after another (default 0: as many as the memory budget needs)";

void addLoadOptions(CLI::App& cmd, LoadOptions& o, LoadText& t) {
  cmd.add_option("--dims", t.dims, "raw input: X,Y,Z");
  cmd.add_option("--type", o.type, "raw input: u8 | i8 | u16 | i16 | u32 | i32 | f32 | f64");
  cmd.add_option("--endian", o.endian, "raw input: little | big (default little)");
  cmd.add_option("--raw-offset", o.rawOffset, "raw input: bytes before the first sample (default 0)");
  cmd.add_option("--spacing", t.spacing, "voxel spacing a,b,c in mm (raw; overrides a file's)");
  cmd.add_option("--grid", o.gridName, "vdb input: grid name (default: the first scalar grid)");
  cmd.add_option("--series", o.series, "DICOM folder: SeriesInstanceUID when it holds several series");
  cmd.add_option("--crop", t.crop, "keep the voxels x0<=x<x1, y0<=y<y1, z0<=z<z1 of the input: x0,y0,z0,x1,y1,z1");
  cmd.add_option("--downsample", o.sampling.downsample, "average N x N x N blocks while reading (default 1)")->check(CLI::Range(1, 64));
  cmd.add_option("--max-memory", t.maxMemory, "refuse inputs needing more than SIZE (512M, 4G; default: half the physical memory)");
}

void applyLoadText(const LoadText& t, LoadOptions& o) {
  if (!t.dims.empty()) o.dims = parseDims(t.dims);
  if (!t.spacing.empty()) o.spacing = parseSpacing(t.spacing);
  if (!t.crop.empty()) o.sampling.crop = parseCrop(t.crop);
  if (!t.maxMemory.empty()) o.maxMemory = parseMemorySize(t.maxMemory);
}

std::string lengthUnit = "max", fallback = "on", fitSmooth = "auto", normals = "auto", silhouette = "auto", viewName = "auto", spaceName = "patient", colourMapText = "viridis", colourRange;
std::vector<std::string> surfaceTexts;
std::string scheme = "cells", pointPss = "grid", splineSampling = "budget", pointShape = "square", presampleMetric = "local";

void addRenderOptions(CLI::App& cmd, RenderSettings& s, LoadText& load, std::string& size,
                      std::string& camera, std::string& method, std::string& precision, std::string& gl, std::string& window, std::string& fitPoints, std::string& range,
                      std::string& light, std::string& colour, bool viewer = false) {
  cmd.add_option("--light", light, "AZ,EL: directional light turned from the view direction in degrees (default 0,0: head light)");
  cmd.add_option("--colour", colour,
                 "colour map: none (default) | curvature (red convex, blue concave) | method (PSS hits and fallback hits in two tints) | "
                 "value (the volume's value at the hit through --colour-map) | labels (an integer volume's label through a palette) | "
                 "mean | gaussian | kmax (--method slim: the blended H, K or largest principal curvature, coolwarm)")
      ->check(CLI::IsMember({"none", "curvature", "method", "value", "labels", "mean", "gaussian", "kmax"}));
  cmd.add_option("--colour-volume", s.colour.volume, "--colour value/labels: take the values from this volume, resampled in world (patient) space");
  cmd.add_option("--colour-map", colourMapText, "--colour value: viridis (default) | magma | gray | coolwarm (diverging)")
      ->check(CLI::IsMember({"viridis", "magma", "gray", "grey", "coolwarm"}));
  cmd.add_option("--colour-range", colourRange, "LO,HI: the values at the colour map's ends (default: the 2nd and 98th percentiles of the values at the hits)");
  cmd.add_option("--label-table", s.colour.labelTable, "--colour labels: a FreeSurfer / 3D Slicer colour table (index name R G B A); default: a 12-hue palette");
  cmd.add_option("--colour-depth", s.colour.depth, "--colour value/labels: sample this many mm behind the surface along the ray (default 0)")
      ->check(CLI::Range(0.0, 1e6))->check(kFinite);
  cmd.add_option("--surface", surfaceTexts, "iso=V[,colour=#rrggbb][,opacity=A]: one of several iso-surfaces composited in depth order (repeatable)");
  cmd.add_option("input", s.input, kInputHelp);
  addLoadOptions(cmd, s.load, load);
  auto* iso = cmd.add_option("--iso", s.iso, "iso-value (default: the input's suggestion, else Otsu's threshold)")->check(kFinite);
  auto* grad = cmd.add_option("--gradient", s.gradientThreshold, "surface of high gradient: |grad f|^2/max^2 >= T")->check(kFinite);
  iso->excludes(grad);
  std::string methodHelp = "rendering method (default: pss for volumes, points for point clouds, slim for .slim models):";
  for (const MethodEntry& e : methodRegistry()) methodHelp += "\n  " + e.name + ": " + e.summary;
  cmd.add_option("--method", method, methodHelp)->check(CLI::IsMember(methodNames()));
  cmd.add_option("--slabs", s.slimSlabs, std::string("slim: ") + kSlabsHelp)->check(CLI::Range(0, 64));
  cmd.add_option("--lod", s.slimLod, "slim: a coarse cover surfel stands for its subtree where it departs from its leaves by at most PX pixels on screen (default 0.5; 0: every leaf)")
      ->check(CLI::Range(0.0, 1000.0))->check(kFinite);
  cmd.add_option("--degree", s.slim.degree, "slim: degree of the surfels' polynomials, 1 | 2 | 3 (default 2)")->check(CLI::Range(1, 3));
  cmd.add_option("--t-err", s.slim.tErr, "slim: T_err of the MDL radius choice in mm (default 0: 3 mean point spacings)")
      ->check(CLI::NonNegativeNumber)->check(kFinite);
  if (!viewer) cmd.add_flag("--ridges", s.slimCrests, "slim: draw crest lines over the image: ridges (kmax maxima) blue, ravines (kmin minima) red");
  if (!viewer) cmd.add_option("--ridge-threshold", s.crestThreshold, "slim, --ridges: the |curvature| a crest reaches in 1/mm (default 0: four times the median over the hits, at least 2 / the bounding radius)")
      ->check(CLI::NonNegativeNumber)->check(kFinite);
  cmd.add_option("--point-h", s.pointH, "points, --method pss: smoothing length h in mean point spacings (default 2)")
      ->check(CLI::Range(0.25, 20.0))->check(kFinite);
  cmd.add_option("--point-iterations", s.pointIterations, "points, --method pss: MLS projections per ray, 1..8 (default 2)")
      ->check(CLI::Range(1, 8));
  cmd.add_option("--point-pss", pointPss, "points, --method pss on the GL backend: grid (default: one pass over a uniform grid) | passes (the paper's multi-pass discs)")
      ->check(CLI::IsMember({"grid", "passes"}));
  cmd.add_flag("--shadows", s.shadows, "points, --method pss: hard shadows of a directional light (--light; default 40,40)");
  CLI::Option* reflect = cmd.add_flag("--reflect", s.reflect, "points, --method pss: one mirror bounce from every hit, mixed in by --reflectivity");
  cmd.add_option("--reflectivity", s.reflectivity, "with --reflect: the mirror's share of a hit's colour, 0..1 (default 0.35)")
      ->check(CLI::Range(0.0, 1.0))->check(kFinite)->needs(reflect);
  cmd.add_option("--point-radius", s.pointRadius, "points: splat radius in mean point spacings (default 1.5)")
      ->check(CLI::Range(0.1, 20.0))->check(kFinite);
  cmd.add_option("--budget", s.budget, "spline: points per frame (default 90000)")->check(CLI::Range(std::uint64_t(1), std::uint64_t(1) << 31));
  cmd.add_option("--d0", s.d0, "spline: pre-sampling stops when every covering sphere is below this radius (default: 0.21 % of the control box's diagonal, the paper's teapot density)")
      ->check(CLI::PositiveNumber)->check(kFinite);
  cmd.add_option("--point-size-offset", s.pointSizeOffset, "spline: draw the points at d + K pixels (K = -1 shows the holes of Fig. 9)")
      ->check(CLI::Range(-8, 8));
  cmd.add_option("--spline-sampling", splineSampling, "spline: budget (default: paper 000's ordered samples) | uniform (the baseline: equal (u, v) grids per patch)")
      ->check(CLI::IsMember({"budget", "uniform"}));
  cmd.add_option("--presample-metric", presampleMetric, "spline: the pre-sampling's Delaunay criterion: local (default: the surface's first fundamental form at each insertion) | surface (one affine map per patch) | domain (the paper's (u, v))")
      ->check(CLI::IsMember({"local", "surface", "domain"}));
  cmd.add_option("--point-shape", pointShape, "spline: square (default: the paper's GL points) | round (discs of diameter d)")
      ->check(CLI::IsMember({"square", "round"}));
  cmd.add_option("--tessellate-steps", s.tessellateSteps, "tessellate: grid steps per patch and direction (default 32, fewer beyond 500 patches: about a million triangles)")->check(CLI::Range(1, 512));
  cmd.add_flag("--smooth", s.smooth, "pre-filter the volume with the 3x3x3 binomial kernel");
  cmd.add_option("--fit-smooth", fitSmooth, "iso-surfaces, the cell scheme: fit the binomial-smoothed volume and undo its curvature "
                 "shrink, while rays still start from the volume's own crossings: auto (default: on from 3% estimated noise) | on | off")
      ->check(CLI::IsMember({"auto", "on", "off"}));
  cmd.add_option("--normals", normals, "iso-surfaces, the cell scheme: the hits' normals from the fits' blend or from the volume's "
                 "gradient there: auto (default: gradient on voxels of 2:1 or more without noise) | fit | gradient")
      ->check(CLI::IsMember({"auto", "fit", "gradient"}));
  cmd.add_option("--silhouette", silhouette, "iso-surfaces, the cell scheme: rays without a trilinear crossing try the fits' surface "
                 "beside their nearest sample: auto (default: on voxels of 2:1 or more) | fits | trilinear")
      ->check(CLI::IsMember({"auto", "fits", "trilinear"}));
  cmd.add_option("--step", s.raycastParams.step, "raycast: march step in voxels (default 0.5)")->check(CLI::Range(0.01, 2.0))->check(kFinite);
  cmd.add_option("--corrector-iterations", s.pss.correctorIterations, "corrector passes for --method pss")->check(CLI::Range(1, 8));
  if (!viewer) cmd.add_option("--backend", s.backend, "gpu | cpu (the double-precision reference)")->check(CLI::IsMember({"gpu", "cpu"}));
  if (!viewer) cmd.add_option("--gl", gl, "headless GL: osmesa | egl")->check(CLI::IsMember({"osmesa", "egl"}));
  cmd.add_option("--size", size, "image size WxH (default 512x512)");
  cmd.add_option("--camera", camera, "azimuth=DEG,elevation=DEG,distance=F (bounding radii)[,panx=F,pany=F]; default 30,20 "
                 "(0,0 for a named --view, whose axis they orbit about) at the distance that fits the bounding sphere");
  cmd.add_option("--view", viewName, "anterior | posterior | left | right | superior | inferior (3D Slicer's axis views in "
                 "patient RAS) | orbit (the --camera angles alone) | auto (default: anterior for volumes with a patient space, else orbit)")
      ->check(CLI::IsMember({"auto", "orbit", "anterior", "posterior", "left", "right", "superior", "inferior"}));
  cmd.add_option("--space", spaceName, "volumes: patient (default: the file's direction matrix and origin, RAS mm) | index (the grid's axes with its spacing)")
      ->check(CLI::IsMember({"patient", "index"}));
  cmd.add_option("--axes", s.axesCode, "volumes: the patient direction each index axis points to, e.g. LPI (i left, j posterior, k inferior), "
                 "in place of the file's directions; for inputs that name no patient space (headsq: LPI)");
  cmd.add_option("--fov", s.camera.fovDeg, "vertical field of view in degrees (default 30)")->check(CLI::Range(1.0, 170.0))->check(kFinite);
  cmd.add_flag("--ortho", s.camera.ortho, "orthographic projection");
  if (!viewer) cmd.add_option("-o,--output", s.output, "image: .png (shaded) or .exr (RGBA, Z, N, P)");
  if (!viewer) cmd.add_flag("--colour-bar", s.colour.bar, "draw the --colour value map and its range into the image");
  if (!viewer) cmd.add_flag("--orientation-marker", s.orientationMarker, "draw the R (red), A (green), S (blue) axes into the image");
  if (!viewer) cmd.add_option("--report", s.report, "JSON report of timings, fragment counts and error");
  cmd.add_option("--range", range, "LO,HI: the contrast kappa and tau scale with (default: the input's range)");
  cmd.add_option("--h", s.pss.h, "smoothing length h in voxels (default 1)")->check(CLI::PositiveNumber)->check(kFinite);
  cmd.add_option("--k", s.pss.k, "slice spacing b = k h, 0.5 < k < 1 (default 0.75)")->check(CLI::Range(0.05, 2.0))->check(kFinite);
  cmd.add_option("--epsilon", s.pss.epsilon, "acceptance distance in voxels (default 0.05)")->check(CLI::PositiveNumber)->check(kFinite);
  cmd.add_option("--kappa", s.pss.kappa, "iso weight width, fraction of range^2 (default 0.03)")->check(CLI::PositiveNumber)->check(kFinite);
  cmd.add_option("--tau", s.pss.tau, "iso threshold |v-f| <= tau range (default 0.35)")->check(CLI::PositiveNumber)->check(kFinite);
  cmd.add_option("--a1", s.pss.a1, "corrector weight a1 in Q = a1 g + (1-a1) g3 (default 0.7)")->check(CLI::Range(0.0, 1.0))->check(kFinite);
  cmd.add_option("--radius", s.pss.radius, "neighbourhood radius in voxels, 1..4 (default 2: 5x5x5)")->check(CLI::Range(1, 4));
  cmd.add_option("--window", window, "neighbour weights: auto (default: box when the estimated noise >= 3.5% of the range on voxels under 2:1 anisotropic, else smooth) | smooth | box (the paper's)")->check(CLI::IsMember({"auto", "smooth", "box"}));
  cmd.add_option("--fit-points", fitPoints,
                 "what fits see of a voxel: crossings (its edges' iso-crossings, the default) | projected | centres (the paper's)")
      ->check(CLI::IsMember({"projected", "centres", "crossings"}));
  cmd.add_option("--crossing-error", s.pss.crossingError,
                 "crossings: the interpolation error off a coarse axis, in smallest-spacing units, that halves a crossing's weight (default 0.03; 0: all alike)")
      ->check(CLI::NonNegativeNumber)->check(kFinite);
  cmd.add_option("--crossing-order", s.pss.crossingOrder,
                 "crossings: 1 linear along the edge, 2 the quadratic through four values where they rise, 3 a blurred step where one fits, else 2; "
                 "4 a blurred step where one fits, else the Lanczos-3 interpolant of six values (default 4 for the cell scheme, 3 for the slice passes)")
      ->check(CLI::Range(1, 4));
  cmd.add_option("--fallback", fallback, "iso-surfaces: pixels the projection leaves empty, or hits behind the first trilinear crossing, get that crossing: on (default) | off")
      ->check(CLI::IsMember({"on", "off"}));
  cmd.add_option("--scheme", scheme,
                 "how pss and predictor find iso-surfaces: cells (default: each crossing cell's fit made once, blended, "
                 "found from the ray's trilinear crossing) | slices (the paper's view-aligned slice passes)")
      ->check(CLI::IsMember({"cells", "slices"}));
  cmd.add_flag("--polish", s.pss.polish, "after acceptance, move onto the ray-polynomial hit and fit again (+1 projection per hit)");
  cmd.add_option("--band", s.pss.band, "candidates need |v-f|/|grad f| <= band voxels (default 2; 0: off, as the paper)")
      ->check(CLI::NonNegativeNumber)->check(kFinite);
  cmd.add_option("--length-unit", lengthUnit, "what the voxel lengths are on anisotropic grids: max (default) | mean | min spacing")
      ->check(CLI::IsMember({"min", "mean", "max"}));
  cmd.add_option("--guard", s.pss.guard, "hit consistency |f-v|/|grad f| <= guard voxels (default 0.5)")->check(CLI::PositiveNumber)->check(kFinite);
  cmd.add_option("--precision", precision, "volume texture: u8 | f16 | f32 (default f16)")->check(CLI::IsMember({"u8", "f16", "f32"}));
  if (!viewer) cmd.add_option("--frames", s.frames, "GPU frames: one warm-up, then medians of the rest (default 1)")->check(CLI::Range(1, 100));
  if (!viewer) cmd.add_flag("!--no-count", s.countFragments, "skip the counting pass (fragment counts read 0)");
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"isopoint: point set surfaces from volumes (predictor-corrector PSS on the GPU)"};
  app.require_subcommand(1);
  RenderSettings s;
  LoadText load;
  std::string size, camera, method, precision = "f16", gl = "osmesa", window = "auto", fitPoints = "crossings", range, light, colour = "none";
  CLI::App* render = app.add_subcommand("render", "render a volume to an image (and a report)");
  addRenderOptions(*render, s, load, size, camera, method, precision, gl, window, fitPoints, range, light, colour);
  ViewSettings view;
  CLI::App* viewCmd = app.add_subcommand("view", "the desktop viewer (GLFW window; no INPUT: the demo phantom)");
  addRenderOptions(*viewCmd, s, load, size, camera, method, precision, gl, window, fitPoints, range, light, colour, true);
  viewCmd->add_option("--script", view.script, "replay actions from FILE, one per line, then exit (README: viewer)");
  viewCmd->add_option("--screenshot-dir", view.screenshotDir, "where S writes PNGs (default: next to the input)");
  viewCmd->add_option("--report", view.report, "on exit, JSON of the interactive and refined frame times");
  viewCmd->add_option("--interactive-method", view.interactiveMethod,
                      "what draws while the view moves (default: the method's own choice; slim: the volume's SLIM, fitted once)")
      ->check(CLI::IsMember(methodNames()));
  viewCmd->add_option("--compare", view.compareMethod,
                      "draw the right half of refined frames with this method (e.g. a point cloud's pss beside its slim)")
      ->check(CLI::IsMember(methodNames()));
  viewCmd->add_option("--interactive-scale", view.interactiveScale, "largest resolution of frames while moving, per axis (default 0.25)")
      ->check(CLI::Range(0.05, 1.0))->check(kFinite);
  viewCmd->add_option("--interactive-ms", view.interactiveTargetMs, "frame time the interactive resolution adapts to (default 100)")
      ->check(CLI::Range(10.0, 5000.0))->check(kFinite);
  viewCmd->add_option("--tile", view.tileSize, "refinement tile size in pixels (default 128)")->check(CLI::Range(16, 4096));
  InfoSettings info;
  LoadText infoLoad;
  CLI::App* infoCmd = app.add_subcommand("info", "what a volume holds: format, dims, type, spacing, orientation, values, memory");
  infoCmd->add_option("input", info.input, kInputHelp)->required();
  addLoadOptions(*infoCmd, info.load, infoLoad);
  ConvertSettings convert;
  LoadText convertLoad;
  CLI::App* convertCmd = app.add_subcommand("convert", "write a volume as NRRD, NIfTI or VDB (by OUTPUT's extension)");
  convertCmd->add_option("input", convert.input, kInputHelp)->required();
  convertCmd->add_option("output", convert.output, "output: .nrrd, .nii, .nii.gz or .vdb")->required();
  convertCmd->add_flag("--compress", convert.write.compress, "NRRD: gzip encoding");
  convertCmd->add_option("--grid-name", convert.write.gridName, "VDB output: grid name (default density)");
  addLoadOptions(*convertCmd, convert.load, convertLoad);
  BenchSettings bench;
  std::string benchSize;
  CLI::App* slimCmd = app.add_subcommand("slim", "SLIM models (paper 002): slim build INPUT... -o model.slim");
  CLI::App* slimBuildCmd = slimCmd->add_subcommand("build", "fit a SLIM model to oriented points or a volume's surface, write a .slim");
  slimCmd->require_subcommand(1);
  SlimBuildSettings slimBuild;
  LoadText slimLoad;
  slimBuildCmd->add_option("inputs", slimBuild.inputs, "point files with normals, synthetic-points: specs or volumes (they merge)")->required();
  slimBuildCmd->add_option("-o,--output", slimBuild.output, "the model: a .slim file")->required();
  slimBuildCmd->add_option("--degree", slimBuild.render.slim.degree, "degree of the surfels' polynomials, 1 | 2 | 3 (default 2)")->check(CLI::Range(1, 3));
  slimBuildCmd->add_option("--t-err", slimBuild.render.slim.tErr, "T_err in mm (default 0: 3 mean point spacings)")->check(CLI::NonNegativeNumber)->check(kFinite);
  slimBuildCmd->add_option("--slabs", slimBuild.render.slimSlabs, kSlabsHelp)->check(CLI::Range(0, 64));
  slimBuildCmd->add_option("--registration", slimBuild.registration, "a Stanford .conf: bmesh FILE tx ty tz qx qy qz qw moves each input (matched by file name)");
  slimBuildCmd->add_option("--iso", slimBuild.render.iso, "volumes: the iso-value (default: the input's suggestion, else Otsu's threshold)")->check(kFinite);
  addLoadOptions(*slimBuildCmd, slimBuild.render.load, slimLoad);
  ExtractSettings extract;
  LoadText extractLoad;
  CLI::App* extractCmd = app.add_subcommand("extract", "a volume's surface as oriented points: extract VOLUME -o points.ply");
  extractCmd->add_option("input", extract.render.input, kInputHelp)->required();
  extractCmd->add_option("-o,--output", extract.output, "the points: a .ply file (binary little-endian x y z nx ny nz value)")->required();
  auto* extractIso = extractCmd->add_option("--iso", extract.render.iso, "the iso-value (default: the input's suggestion, else Otsu's threshold)")->check(kFinite);
  extractCmd->add_option("--gradient", extract.render.gradientThreshold, "the surface of high gradient: |grad f|^2/max^2 >= T")
      ->check(kFinite)->excludes(extractIso);
  extractCmd->add_option("--point-spacing", extract.spacing, "thin the points: no two closer than this (mm; default 0: every sample; --spacing is the voxel spacing, as everywhere)")
      ->check(CLI::NonNegativeNumber)->check(kFinite);
  extractCmd->add_flag("--from-mesh", extract.fromMesh, "marching-cubes vertices (OpenVDB volumeToMesh) instead of the PSS samples");
  std::string extractFitSmooth = "auto";
  extractCmd->add_option("--fit-smooth", extractFitSmooth, "the fits on the binomial-smoothed volume, its shrink undone, as render: auto (default: from 3% estimated noise) | on | off")
      ->check(CLI::IsMember({"auto", "on", "off"}));
  addLoadOptions(*extractCmd, extract.render.load, extractLoad);
  CLI::App* benchCmd = app.add_subcommand("bench", "speed against error: a matrix of inputs x methods -> bench.{json,csv,md,png}");
  benchCmd->add_option("--suite", bench.suite, "quick (under 3 minutes on 2 cores) | full")->check(CLI::IsMember({"quick", "full"}));
  benchCmd->add_option("--size", benchSize, "image size WxH (default: quick 128x128, full 256x256)");
  benchCmd->add_option("--out", bench.outDir, "output folder (default out/bench)");
  benchCmd->add_option("--frames", bench.frames, "frames per record: one warm-up, medians of the rest")->check(CLI::Range(2, 50));
  benchCmd->add_option("--data", bench.dataDir, "../shared/data, for the real CT inputs of the full suite");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    if (e.get_exit_code() == 0) return app.exit(e);  // --help
    // Every other parse error is a usage error: exit 2, said as isopoint's own messages are.
    std::string command;
    for (const CLI::App* sub : app.get_subcommands()) command = sub->get_name();
    std::fprintf(stderr, "isopoint%s%s: %s\nRun isopoint%s%s --help for the options.\n", command.empty() ? "" : " ",
                 command.c_str(), e.what(), command.empty() ? "" : " ", command.c_str());
    return 2;
  }
  if (infoCmd->parsed() || convertCmd->parsed()) {
    const char* name = infoCmd->parsed() ? "info" : "convert";
    try {  // option values that are wrong in themselves: usage errors, exit 2
      applyLoadText(infoCmd->parsed() ? infoLoad : convertLoad, infoCmd->parsed() ? info.load : convert.load);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "isopoint %s: %s\n", name, e.what());
      return 2;
    }
    try {
      if (infoCmd->parsed()) return runInfo(info, std::cout);
      return runConvert(convert, std::cout);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "isopoint %s: %s\n", name, e.what());
      return 1;
    }
  }
  if (slimBuildCmd->parsed()) {
    try {
      applyLoadText(slimLoad, slimBuild.render.load);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "isopoint slim build: %s\n", e.what());
      return 2;
    }
    try {
      return runSlimBuild(slimBuild, std::cout);
    } catch (const UsageError& e) {
      std::fprintf(stderr, "isopoint slim build: %s\n", e.what());
      return 2;
    } catch (const std::exception& e) {
      std::fprintf(stderr, "isopoint slim build: %s\n", e.what());
      return 1;
    }
  }
  if (extractCmd->parsed()) {
    try {
      applyLoadText(extractLoad, extract.render.load);
      extract.render.fitSmooth = extractFitSmooth == "on" ? FitSmooth::On : extractFitSmooth == "off" ? FitSmooth::Off : FitSmooth::Auto;
    } catch (const std::exception& e) {
      std::fprintf(stderr, "isopoint extract: %s\n", e.what());
      return 2;
    }
    try {
      return runExtract(extract, std::cout);
    } catch (const UsageError& e) {
      std::fprintf(stderr, "isopoint extract: %s\n", e.what());
      return 2;
    } catch (const std::exception& e) {
      std::fprintf(stderr, "isopoint extract: %s\n", e.what());
      return 1;
    }
  }
  if (benchCmd->parsed()) {
    try {
      if (!benchSize.empty()) {
        glm::ivec2 wh = parseSize(benchSize);
        bench.width = wh.x;
        bench.height = wh.y;
      }
      int n = runBench(bench);
      std::printf("%d records -> %s/bench.{json,csv,md,png}\n", n, bench.outDir.c_str());
      return 0;
    } catch (const std::exception& e) {
      std::fprintf(stderr, "isopoint bench: %s\n", e.what());
      return 1;
    }
  }
  try {
    applyLoadText(load, s.load);
    if (!size.empty()) {
      glm::ivec2 wh = parseSize(size);
      s.width = wh.x;
      s.height = wh.y;
    }
    s.camera.fitDistance = true;  // unless --camera gives a distance
    s.camera.view = *parseViewPreset(viewName);
    s.patientSpace = spaceName == "patient";
    if (!camera.empty()) parseCamera(camera, s.camera);
    if (!range.empty()) s.valueRange = parseRange(range);
    if (!light.empty()) {
      glm::dvec2 azEl = parseLight(light);
      s.shading.lightAzimuthDeg = azEl.x;
      s.shading.lightElevationDeg = azEl.y;
    } else if (s.shadows) {  // the head light casts no shadow a viewer could see
      s.shading.lightAzimuthDeg = 40.0;
      s.shading.lightElevationDeg = 40.0;
    }
    s.shading.colourMap = colour == "curvature" ? ColourMap::Curvature : colour == "method" ? ColourMap::Method
                          : colour == "value"   ? ColourMap::Value    : colour == "labels" ? ColourMap::Labels
                          : colour == "mean"    ? ColourMap::MeanCurvature : colour == "gaussian" ? ColourMap::GaussianCurvature
                          : colour == "kmax"    ? ColourMap::MaxCurvature  : ColourMap::None;
    s.colour.map = *parseColourMapName(colourMapText);
    if (!colourRange.empty()) s.colour.range = parseRange(colourRange);
    for (const std::string& t : surfaceTexts) s.surfaces.push_back(parseSurface(t));
    if (!s.surfaces.empty() && (s.iso || s.gradientThreshold)) throw UsageError("--surface gives each surface's iso-value: drop --iso / --gradient");
    s.method = method;
    // The spline mode's embedded default is the teapot, as the phantom is the volume methods'.
    const CLI::App* command = viewCmd->parsed() ? viewCmd : render;
    if (command->count("input") == 0 && (method == "spline" || method == "tessellate")) s.input = kPatchDemoInput;
    s.pss.fallback = fallback == "on";
    s.fitSmooth = fitSmooth == "on" ? FitSmooth::On : fitSmooth == "off" ? FitSmooth::Off : FitSmooth::Auto;
    s.normals = normals == "fit" ? NormalSource::Fit : normals == "gradient" ? NormalSource::Gradient : NormalSource::Auto;
    s.silhouette = silhouette == "fits" ? RenderSettings::Silhouette::Fits
                   : silhouette == "trilinear" ? RenderSettings::Silhouette::Trilinear : RenderSettings::Silhouette::Auto;
    s.pointPasses = pointPss == "passes";
    s.uniformSampling = splineSampling == "uniform";
    s.roundPoints = pointShape == "round";
    s.presampleMetric = presampleMetric == "domain" ? SampleMetric::Domain : presampleMetric == "surface" ? SampleMetric::Surface : SampleMetric::Local;
    s.pss.scheme = scheme == "slices" ? PssScheme::Slices : PssScheme::Cells;
    s.pss.lengthUnit = lengthUnit == "max"    ? PssParams::LengthUnit::MaxSpacing
                       : lengthUnit == "mean" ? PssParams::LengthUnit::MeanSpacing
                                              : PssParams::LengthUnit::MinSpacing;
    s.precision = gpu::parsePrecision(precision);
    s.pss.fitPoints = fitPoints == "centres" ? FitPoints::Centres : fitPoints == "crossings" ? FitPoints::Crossings : FitPoints::Projected;
    s.autoWindow = window == "auto";
    s.autoRadius = command->count("--radius") == 0;
    s.pss.window = window == "box" ? NeighbourWindow::Box : NeighbourWindow::Smooth;
    s.gl = gl == "egl" ? gpu::ContextKind::Egl : gpu::ContextKind::OSMesa;
    s.progress = isatty(STDERR_FILENO);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "isopoint %s: %s\n", viewCmd->parsed() ? "view" : "render", e.what());
    return 2;
  }
  if (viewCmd->parsed()) {
    if (size.empty()) s.width = 1024, s.height = 768;
    view.render = s;
    try {
      return runView(view);
    } catch (const UsageError& e) {  // what the command line asked cannot be drawn: a usage error
      std::fprintf(stderr, "isopoint view: %s\n", e.what());
      return 2;
    } catch (const std::exception& e) {
      std::fprintf(stderr, "isopoint view: %s\n", e.what());
      return 1;
    }
  }
  try {
    RenderRun run = runRender(s);
    for (const std::string& n : run.notes) std::fprintf(stderr, "isopoint: %s\n", n.c_str());
    std::printf("%s %s %dx%d: %zu hit pixels, extract %.1f ms, total %.1f ms%s%s\n", run.method.c_str(), s.backend.c_str(),
                s.width, s.height, run.hitPixels, run.timingsMs["extract"], run.timingsMs["total"],
                s.output.empty() ? "" : " -> ", s.output.c_str());
    if (run.error)
      std::printf("error vs truth: rms %.4f vox, p95 %.4f, max %.4f, normal %.2f deg, coverage %.4f, false hits %.4f\n",
                  run.error->rmsVox, run.error->p95Vox, run.error->maxVox, run.error->normalMeanDeg, run.error->coverage,
                  run.error->falseHitRate);
  } catch (const UsageError& e) {
    std::fprintf(stderr, "isopoint render: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "isopoint render: %s\n", e.what());
    return 1;
  }
  return 0;
}
