#include "app/bench_command.h"

#include <sys/utsname.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <sstream>

#include "app/image_output.h"
#include "app/json.h"
#include "app/plot.h"
#include "app/render_command.h"
#include "volumes/scenes.h"

namespace isopoint {

namespace {

struct BenchCase {
  std::string input, variant;
  RenderSettings settings;
};

// The method/parameter variants; the quick suite runs those before the "full only" line.
std::vector<std::pair<std::string, RenderSettings>> variants(bool full) {
  std::vector<std::pair<std::string, RenderSettings>> v;
  RenderSettings base;
  base.countFragments = full;  // the counting pass compiles a second shader: seconds on llvmpipe
  // The bench's one camera for every input (the orbit at 3 bounding radii), so that its tables
  // compare across versions; patient-space inputs are not turned to their anterior view.
  base.camera.view = ViewPreset::Orbit;
  base.camera.distance = 3.0;
  auto add = [&](const std::string& name, auto&& edit) {
    RenderSettings s = base;
    edit(s);
    v.emplace_back(name, s);
  };
  // "pss" is the default: the window chosen from the estimated noise.
  add("pss", [](RenderSettings&) {});
  add("predictor", [](RenderSettings& s) { s.method = "predictor"; });
  auto box = [](RenderSettings& s) {
    s.autoWindow = false;
    s.pss.window = NeighbourWindow::Box;
  };
  add("pss-box", box);
  add("pss-paper", [&](RenderSettings& s) {  // paper 001's scheme: box, voxel centres, no band, no fallback
    box(s);
    s.pss.fitPoints = FitPoints::Centres;
    s.pss.band = 0;
    s.pss.fallback = false;
    s.pss.lengthUnit = PssParams::LengthUnit::MinSpacing;
    s.pss.scheme = PssScheme::Slices;
  });
  add("pss-slices", [](RenderSettings& s) { s.pss.scheme = PssScheme::Slices; });  // the default before issue 13
  add("raycast", [](RenderSettings& s) { s.method = "raycast"; });
  add("raycast-smooth", [](RenderSettings& s) {
    s.method = "raycast";
    s.smooth = true;
  });
  add("mesh", [](RenderSettings& s) { s.method = "mesh"; });
  add("slim", [](RenderSettings& s) { s.method = "slim"; });  // fitted to the volume's PSS samples (issue 14)
  if (!full) return v;
  add("pss-projected", [](RenderSettings& s) { s.pss.fitPoints = FitPoints::Projected; });  // the default before issue 12
  add("pss-linear-crossings", [](RenderSettings& s) { s.pss.crossingOrder = 1; });  // straight-line crossings, the default before the profile's
  add("pss-no-fallback", [](RenderSettings& s) { s.pss.fallback = false; });
  add("pss-smooth", [](RenderSettings& s) {
    s.autoWindow = false;
    s.pss.window = NeighbourWindow::Smooth;
  });
  add("pss-h1.5", [](RenderSettings& s) { s.pss.h = 1.5; });
  add("pss-h2", [](RenderSettings& s) { s.pss.h = 2.0; });
  add("pss-2it", [](RenderSettings& s) { s.pss.correctorIterations = 2; });
  add("pss-3it", [](RenderSettings& s) { s.pss.correctorIterations = 3; });
  add("pss-u8", [](RenderSettings& s) { s.precision = gpu::TexturePrecision::U8; });
  add("pss-f32", [](RenderSettings& s) { s.precision = gpu::TexturePrecision::F32; });
  add("pss-k0.5", [](RenderSettings& s) { s.pss.k = 0.5; });
  add("pss-k1.0", [](RenderSettings& s) { s.pss.k = 1.0; });
  add("pss-box-r3", [&](RenderSettings& s) {
    box(s);
    s.pss.radius = 3;
  });
  return v;
}

std::string machineDescription() {
  utsname u{};
  uname(&u);
  std::ostringstream s;
  s << u.sysname << " " << u.release << " " << u.machine << ", " << sysconf(_SC_NPROCESSORS_ONLN) << " cores";
  return s.str();
}

double timing(const RenderRun& r, const char* key) {
  auto it = r.timingsMs.find(key);
  return it == r.timingsMs.end() ? 0.0 : it->second;
}

// A count, or empty (CSV) when the run kept none.
std::string counted(const RenderRun& r, const char* name) { return r.counted ? std::to_string(r.counter(name)) : std::string(); }

}  // namespace

int runBench(const BenchSettings& b) {
  const bool full = b.suite == "full";
  if (!full && b.suite != "quick") throw std::invalid_argument("unknown suite '" + b.suite + "' (quick or full)");
  const int w = b.width ? b.width : (full ? 256 : 128), h = b.height ? b.height : w;
  const int frames = b.frames ? b.frames : (full ? 5 : 3);
  std::vector<std::string> noises = full ? std::vector<std::string>{"0", "0.02", "0.05", "0.1"} : std::vector<std::string>{"0", "0.05"};
  std::vector<BenchCase> cases;
  auto vars = variants(full);
  for (const char* shape : {"sphere", "torus", "ml"})
    for (const std::string& noise : noises)
      for (const auto& [name, s] : vars) {
        // Marschner-Lobb is surface everywhere (7-40 s a PSS frame here): both suites keep its
        // clean volume only, with the default PSS and the baselines (the full suite adds the
        // predictor and the box window), so that the full suite ends in well under an hour.
        if (std::string(shape) == "ml") {
          bool kept = name == "pss" || name == "mesh" || name.rfind("raycast", 0) == 0 ||
                      (full && (name == "predictor" || name == "pss-box"));
          if (noise != "0" || !kept) continue;
        }
        cases.push_back({std::string("synthetic:") + shape + ",noise=" + noise, name, s});
      }
  // Inputs without truth: time only, the default PSS and the ray caster.
  std::vector<std::string> timeOnly = {"synthetic:phantom" + std::string(full ? "" : ",n=96")};
  if (full && !b.dataDir.empty() && std::filesystem::exists(b.dataDir + "/volumes/tooth/tooth.nhdr"))
    timeOnly.push_back(b.dataDir + "/volumes/tooth/tooth.nhdr");
  for (const std::string& in : timeOnly)
    for (const auto& [name, s] : vars)
      if (name == "pss" || name == "raycast" || name == "mesh" || name == "slim") cases.push_back({in, name, s});
  // Point scenes (their default method): points on the same analytic surfaces, with truth.
  RenderSettings pointSettings;
  pointSettings.countFragments = full;
  std::vector<std::string> pointInputs = {"synthetic-points:sphere,count=20000", "synthetic-points:torus,count=20000"};
  if (full) pointInputs.push_back("synthetic-points:sphere,count=20000,sigma=0.1");
  if (full && !b.dataDir.empty() && std::filesystem::exists(b.dataDir + "/points/cgal/kitten.xyz"))
    pointInputs.push_back(b.dataDir + "/points/cgal/kitten.xyz");
  if (full && !b.dataDir.empty() && std::filesystem::exists(b.dataDir + "/points/bunny/bun_zipper.ply"))
    pointInputs.push_back(b.dataDir + "/points/bunny/bun_zipper.ply");
  RenderSettings pointSlim = pointSettings, pointPss = pointSettings;
  pointSlim.method = "slim";
  pointPss.method = "pss";  // the point PSS ray traced (paper 001 section 5.2), 2 projections
  for (const std::string& in : pointInputs) {
    cases.push_back({in, "points", pointSettings});
    cases.push_back({in, "slim", pointSlim});  // the model's build is the record's timings_ms.build
    cases.push_back({in, "point-pss", pointPss});
  }
  if (full) {  // the paper's multi-pass version on its own Table 2 input
    RenderSettings passes = pointPss;
    passes.pointPasses = true;
    if (!b.dataDir.empty() && std::filesystem::exists(b.dataDir + "/points/bunny/bun_zipper.ply"))
      cases.push_back({b.dataDir + "/points/bunny/bun_zipper.ply", "point-pss-passes", passes});
  }
  // Patch sets (paper 000): the teapot's budget-sampled points against its tessellation; the full
  // suite adds the teapot cut into 8 192 patches (the selection's scaling) and the BPT teaset.
  {
    RenderSettings spline, tessellate;
    spline.method = "spline";
    tessellate.method = "tessellate";
    std::vector<std::string> patchInputs = {kPatchDemoInput};
    if (full) patchInputs.push_back(std::string(kPatchDemoInput) + ",split=16");
    if (full && !b.dataDir.empty() && std::filesystem::exists(b.dataDir + "/bezier/bpt/teacup.bpt"))
      for (const char* f : {"teacup.bpt", "teaspoon.bpt"}) patchInputs.push_back(b.dataDir + "/bezier/bpt/" + f);
    for (const std::string& in : patchInputs) {
      cases.push_back({in, "spline", spline});
      cases.push_back({in, "tessellate", tessellate});
    }
  }

  std::unique_ptr<gpu::Context> ctx = gpu::createHeadlessContext(gpu::ContextKind::OSMesa);
  JsonWriter json;
  json.beginObject();
  json.value("suite", b.suite).value("machine", machineDescription()).value("gl_renderer", ctx->renderer());
  json.value("frames", frames).value("width", w).value("height", h);
  json.beginArray("records");
  std::ostringstream csv, md;
  csv << "input,variant,method,width,height,extract_ms,shade_ms,total_ms,rms_vox,p95_vox,max_vox,normal_mean_deg,coverage,"
         "false_hit_rate,candidates,hits,hit_pixels,nan_pixels\n";
  md << "| input | variant | extract (ms) | total (ms) | rms (vox) | p95 | max | normal (deg) | coverage | false hits | candidates | hits |\n"
        "|---|---|--:|--:|--:|--:|--:|--:|--:|--:|--:|--:|\n";
  std::vector<std::string> seriesNames;
  for (const auto& v : vars) seriesNames.push_back(v.first);
  seriesNames.push_back("points");
  seriesNames.push_back("point-pss");
  seriesNames.push_back("point-pss-passes");
  std::vector<PlotPoint> points;
  int done = 0;
  for (BenchCase& c : cases) {
    RenderSettings s = c.settings;
    s.input = c.input;
    s.width = w;
    s.height = h;
    s.frames = frames;
    auto t0 = std::chrono::steady_clock::now();
    Scene scene = loadScene(s.input, s.load, renderBytesPerPoint(s));
    double loadMs = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    RenderRun run = renderScene(std::move(scene), s, ctx.get());
    run.timingsMs["load"] = loadMs;
    run.timingsMs["total"] += loadMs;
    // A record is the render report with the variant's name added.
    std::string record = renderReportJson(s, run);
    record.pop_back();  // trailing newline
    json.raw("", "{\n\"variant\": " + JsonWriter::quote(c.variant) + "," + record.substr(1));
    char line[1024];
    const ImageError e = run.error.value_or(ImageError{});
    // Inputs hold commas (synthetic specs): the field is quoted, as RFC 4180 has it.
    std::snprintf(line, sizeof line, "\"%s\",%s,%s,%d,%d,%.3f,%.3f,%.3f,%.6f,%.6f,%.6f,%.4f,%.6f,%.6f,%s,%s,%zu,%zu\n",
                  c.input.c_str(), c.variant.c_str(), run.method.c_str(), w, h, timing(run, "extract"), timing(run, "shade"),
                  timing(run, "total"), run.error ? e.rmsVox : NAN, run.error ? e.p95Vox : NAN, run.error ? e.maxVox : NAN,
                  run.error ? e.normalMeanDeg : NAN, run.error ? e.coverage : NAN, run.error ? e.falseHitRate : NAN,
                  counted(run, "candidates").c_str(), counted(run, "hits").c_str(), run.hitPixels, run.nanPixels);
    csv << line;
    if (run.error)
      std::snprintf(line, sizeof line, "| %s | %s | %.0f | %.0f | %.4f | %.4f | %.3f | %.2f | %.4f | %.4f | %s | %s |\n",
                    c.input.c_str(), c.variant.c_str(), timing(run, "extract"), timing(run, "total"), e.rmsVox, e.p95Vox,
                    e.maxVox, e.normalMeanDeg, e.coverage, e.falseHitRate, counted(run, "candidates").c_str(),
                    counted(run, "hits").c_str());
    else
      std::snprintf(line, sizeof line, "| %s | %s | %.0f | %.0f | – | – | – | – | – | – | %s | %s |\n", c.input.c_str(),
                    c.variant.c_str(), timing(run, "extract"), timing(run, "total"), counted(run, "candidates").c_str(),
                    counted(run, "hits").c_str());
    md << line;
    if (run.error) {
      int series = int(std::find(seriesNames.begin(), seriesNames.end(), c.variant) - seriesNames.begin());
      points.push_back({timing(run, "extract"), std::max(e.rmsVox, 1e-4), series});
    }
    std::fprintf(stderr, "\rbench %d/%zu", ++done, cases.size());
  }
  std::fprintf(stderr, "\n");
  json.endArray().endObject();
  std::filesystem::create_directories(b.outDir);
  writeFileAtomically(b.outDir + "/bench.json", json.str());
  writeFileAtomically(b.outDir + "/bench.csv", csv.str());
  writeFileAtomically(b.outDir + "/bench.md", md.str());
  PlotSpec plot;
  plot.title = "isopoint bench --suite " + b.suite + " (" + std::to_string(w) + "x" + std::to_string(h) + ", " + ctx->renderer() + ")";
  plot.xLabel = "extract time per frame (ms, median)";
  plot.yLabel = "RMS error (voxels)";
  plot.series = seriesNames;
  writeScatterPlot(b.outDir + "/bench.png", plot, points);
  return int(cases.size());
}

}  // namespace isopoint
