// The desktop viewer: its camera controller and script language (no window), and `isopoint view
// --script` under Xvfb against `isopoint render` with the same camera and parameters, for a
// volume and for point scenes.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include <OpenImageIO/imageio.h>
#include <unistd.h>

#include "app/method_registry.h"
#include "app/options.h"
#include "app/view_camera.h"
#include "app/view_panel.h"
#include "app/view_script.h"
#include "tests/test_support.h"
#include "volumes/writers.h"

namespace fs = std::filesystem;
using namespace isopoint;

namespace {

struct Result {
  int code;
  std::string output;
};

Result shell(const std::string& cmd) {
  FILE* p = popen((cmd + " 2>&1").c_str(), "r");
  std::string out;
  char buf[4096];
  while (std::size_t n = fread(buf, 1, sizeof buf, p)) out.append(buf, n);
  int status = pclose(p);
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, out};
}

std::vector<unsigned char> readRgba(const std::string& path, int& w, int& h) {
  auto in = OIIO::ImageInput::open(path);
  if (!in) return {};
  const OIIO::ImageSpec& spec = in->spec();
  w = spec.width;
  h = spec.height;
  std::vector<unsigned char> px(std::size_t(w) * h * 4, 255);
  bool ok = in->read_image(0, 0, 0, std::min(spec.nchannels, 4), OIIO::TypeDesc::UINT8, px.data(), 4);
  return ok ? px : std::vector<unsigned char>{};
}

// Fraction of pixels whose largest channel difference is at most `tolerance`.
double agreement(const std::string& a, const std::string& b, int tolerance) {
  int wa, ha, wb, hb;
  auto pa = readRgba(a, wa, ha), pb = readRgba(b, wb, hb);
  if (pa.empty() || pb.empty() || wa != wb || ha != hb) return -1.0;
  std::size_t same = 0;
  for (std::size_t i = 0; i < pa.size(); i += 4) {
    int d = 0;
    for (int c = 0; c < 3; ++c) d = std::max(d, std::abs(int(pa[i + c]) - int(pb[i + c])));
    same += d <= tolerance;
  }
  return double(same) / double(pa.size() / 4);
}

bool haveXvfb() { return shell("command -v xvfb-run").code == 0; }

// "xvfb-run -a -f AUTH -s '-screen 0 WxHx24' ": with its own auth file xvfb-run makes no temporary
// folder, whose removal once failed a run ("problem while cleaning up temporary directory", exit 5).
std::string xvfbRun(const char* screen = "640x480x24") {
  static int calls = 0;
  const fs::path auth = fs::temp_directory_path() / ("isopoint_xauth_" + std::to_string(::getpid()) + "_" + std::to_string(++calls));
  return "xvfb-run -a -f " + auth.string() + " -s '-screen 0 " + screen + "' ";
}

std::string readText(const std::string& path) {
  std::ifstream f(path);
  std::stringstream text;
  text << f.rdbuf();
  return text.str();
}

// Where a world point lands in a camera's image: pixel x to the right, y down from the top.
glm::dvec2 pixelOf(const Camera& camera, const glm::dvec3& p) {
  glm::dvec4 clip = camera.projection() * camera.view() * glm::dvec4(p, 1.0);
  glm::dvec2 ndc = glm::dvec2(clip) / clip.w;
  return {(0.5 + 0.5 * ndc.x) * camera.width(), (0.5 - 0.5 * ndc.y) * camera.height()};
}

// A viewer that records what a script asks of it.
struct RecordingTarget final : ScriptTarget {
  bool refined = false, capturing = false, quitAsked = false;
  std::string unwritable;  // a screenshot path that fails
  glm::ivec2 size{100, 100};
  std::vector<std::string> log;

  [[nodiscard]] bool frameRefined() const override { return refined; }
  void screenshot(const std::string& path) override {
    if (path == unwritable) throw std::runtime_error(path + ": cannot write");
    log.push_back("screenshot " + path);
  }
  void captureWindow(const std::string& path) override {
    capturing = true;
    log.push_back("capture " + path);
  }
  [[nodiscard]] bool capturePending() const override { return capturing; }
  void setCamera(const CameraSpec& view) override { log.push_back("camera " + std::to_string(int(view.azimuthDeg))); }
  void setIso(double iso) override { log.push_back("iso " + std::to_string(int(iso))); }
  void setGradient(double) override { log.push_back("gradient"); }
  void setMethod(const std::string& name) override { log.push_back("method " + name); }
  void addSurface(const SurfaceLayer& layer) override { log.push_back("surface " + std::to_string(int(layer.iso))); }
  void clearSurfaces() override { log.push_back("surface clear"); }
  void requestWindowSize(int w, int h) override { log.push_back("size " + std::to_string(w) + "x" + std::to_string(h)); }
  [[nodiscard]] glm::ivec2 windowSize() override { return size; }
  void adoptWindowSize() override { log.push_back("adopt"); }
  void quit() override { quitAsked = true; }
};

using Log = std::vector<std::string>;

// The images of one camera from `isopoint view --script` and from `isopoint render`, and the view's report.
struct ViewAndRender {
  std::vector<std::pair<std::string, std::string>> images;  // (view, render) per camera
  std::string report;
};

// Replays `size WxH`, then per camera `camera ...` and `screenshot`, in `isopoint view INPUT`, and
// renders the same cameras with `isopoint render`.

ViewAndRender viewAndRender(const fs::path& dir, const std::string& input, const std::vector<std::string>& cameras,
                            const std::string& size, const std::string& options = "") {
  ViewAndRender out;
  const std::string script = (dir / "s.txt").string();
  std::ofstream f(script);
  f << "size " << size << "\n";
  for (std::size_t i = 0; i < cameras.size(); ++i) {
    out.images.emplace_back((dir / ("v" + std::to_string(i) + ".png")).string(), (dir / ("r" + std::to_string(i) + ".png")).string());
    f << "camera " << cameras[i] << "\nscreenshot " << out.images.back().first << "\n";
  }
  f.close();
  const std::string report = (dir / "view.json").string();
  Result v = shell(xvfbRun() + std::string(ISOPOINT_EXE) + " view '" + input + "' --script " +
                   script + " --report " + report + options);
  EXPECT_EQ(v.code, 0) << v.output;
  for (std::size_t i = 0; i < cameras.size(); ++i) {
    Result r = shell(std::string(ISOPOINT_EXE) + " render '" + input + "' --size " + size + " --no-count --camera " + cameras[i] +
                     " -o " + out.images[i].second + options);
    EXPECT_EQ(r.code, 0) << r.output;
  }
  out.report = readText(report);
  return out;
}

}  // namespace

TEST(ViewScript, ParsesEveryActionAndNamesTheLineOfAnUnknownOne) {
  auto actions = parseViewScript(
      "# a figure\n"
      "size 320x200\n"
      "camera azimuth=45,elevation=10\n"
      "camera distance=2.5   # keeps azimuth and elevation\n"
      "iso 0.4\n"
      "gradient 0.2\n"
      "method predictor\n"
      "method points\n"
      "\n"
      "wait\n"
      "screenshot out/a.png\n"
      "quit\n",
      "fig.txt");
  ASSERT_EQ(actions.size(), 10u);
  EXPECT_EQ(actions[0].kind, ViewAction::Kind::Size);
  EXPECT_EQ(actions[0].width, 320);
  EXPECT_EQ(actions[0].height, 200);
  EXPECT_EQ(actions[2].kind, ViewAction::Kind::Camera);
  EXPECT_DOUBLE_EQ(actions[2].camera.azimuthDeg, 45.0);
  EXPECT_DOUBLE_EQ(actions[2].camera.distance, 2.5);
  EXPECT_EQ(actions[2].line, 4);
  EXPECT_DOUBLE_EQ(actions[3].value, 0.4);
  EXPECT_EQ(actions[4].kind, ViewAction::Kind::Gradient);
  EXPECT_EQ(actions[5].text, "predictor");
  EXPECT_EQ(actions[6].text, "points");  // any registry name: the scene kind is checked when it runs
  EXPECT_EQ(actions[8].text, "out/a.png");
  EXPECT_EQ(actions[9].kind, ViewAction::Kind::Quit);
  for (const char* bad : {"fly 3\n", "iso\n", "iso nan\n", "method marching\n", "size 0x4\n", "wait now\n",
                          "camera tilt=3\n"}) {
    try {
      (void)parseViewScript(std::string("wait\n") + bad, "s.txt");
      ADD_FAILURE() << "no error for " << bad;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find("s.txt:2:"), std::string::npos) << e.what();
    }
  }
}

TEST(ViewScript, AnUnknownMethodNamesTheLineAndEveryRegisteredMethod) {
  try {
    (void)parseViewScript("wait\n\nmethod marching\n", "m.txt");
    FAIL() << "no error for an unknown method";
  } catch (const std::invalid_argument& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("m.txt:3: unknown method 'marching'"), std::string::npos) << what;
    for (const std::string& name : methodNames()) EXPECT_NE(what.find(name), std::string::npos) << name << ": " << what;
  }
}

// ---- ScriptRunner against a recording target: the blocking rules without a window ----------

TEST(ViewScriptRunner, WaitAndScreenshotBlockUntilTheFrameIsRefinedThenTheScriptEndsTheSession) {
  RecordingTarget target;
  ScriptRunner runner(parseViewScript("iso 3\nwait\nscreenshot a.png\nmethod predictor\n", "s.txt"), "s.txt");
  runner.step(target);
  EXPECT_EQ(target.log, Log({"iso 3"}));
  runner.step(target);
  EXPECT_EQ(target.log, Log({"iso 3"}));
  EXPECT_FALSE(runner.done());
  EXPECT_FALSE(target.quitAsked);
  target.refined = true;
  runner.step(target);
  EXPECT_EQ(target.log, Log({"iso 3", "screenshot a.png", "method predictor"}));
  EXPECT_TRUE(runner.done());
  EXPECT_TRUE(target.quitAsked);
  EXPECT_TRUE(runner.failure().empty());
}

TEST(ViewScriptRunner, CaptureWaitsUntilTheWindowHasBeenWritten) {
  RecordingTarget target;
  ScriptRunner runner(parseViewScript("capture c.png\ncamera azimuth=10\n", "s.txt"), "s.txt");
  runner.step(target);
  EXPECT_TRUE(target.log.empty());  // not refined yet
  target.refined = true;
  runner.step(target);
  runner.step(target);
  EXPECT_EQ(target.log, Log({"capture c.png"}));  // requested once, then waiting for the drawn frame
  target.capturing = false;
  runner.step(target);
  EXPECT_EQ(target.log, Log({"capture c.png", "camera 10"}));
  EXPECT_TRUE(target.quitAsked);
}

TEST(ViewScriptRunner, SizeWaitsForTheWindowManagerThenAdoptsTheSize) {
  RecordingTarget target;
  target.refined = true;
  ScriptRunner runner(parseViewScript("size 320x200\nwait\n", "s.txt"), "s.txt");
  runner.step(target);
  runner.step(target);
  EXPECT_EQ(target.log, Log({"size 320x200"}));  // still 100x100, well within the patience
  target.size = {320, 200};
  runner.step(target);
  EXPECT_EQ(target.log, Log({"size 320x200", "adopt"}));
  EXPECT_TRUE(runner.done());
}

TEST(ViewScriptRunner, AFailingActionStopsTheScriptNamingFileAndLine) {
  RecordingTarget target;
  target.refined = true;
  target.unwritable = "/nope/a.png";
  ScriptRunner runner(parseViewScript("wait\nscreenshot /nope/a.png\niso 3\n", "s.txt"), "s.txt");
  runner.step(target);
  EXPECT_EQ(runner.failure(), "s.txt:2: /nope/a.png: cannot write");
  EXPECT_TRUE(target.log.empty());  // the iso after it never ran
  EXPECT_TRUE(runner.done());
  EXPECT_TRUE(target.quitAsked);
}

TEST(ViewScriptRunner, QuitEndsTheSessionBeforeTheRest) {
  RecordingTarget target;
  ScriptRunner runner(parseViewScript("quit\niso 3\n", "s.txt"), "s.txt");
  runner.step(target);
  EXPECT_TRUE(target.quitAsked);
  EXPECT_TRUE(target.log.empty());
  RecordingTarget idle;
  ScriptRunner none({}, "");
  none.step(idle);
  EXPECT_TRUE(none.done());
  EXPECT_FALSE(idle.quitAsked);  // without a script the session is the user's
}

// ---- CameraController: the pointer's effect on the spec, checked against hand-computed values --

TEST(ViewCamera, OrbitTurnsFourTenthsOfADegreePerPixelAndStopsShortOfThePoles) {
  CameraSpec start;  // azimuth 30, elevation 20, distance 3
  CameraController c(start);
  c.orbit(100, -50);  // right 100 px: azimuth -40 deg; up 50 px: elevation -20 deg
  EXPECT_NEAR(c.spec().azimuthDeg, -10.0, 1e-12);
  EXPECT_NEAR(c.spec().elevationDeg, 0.0, 1e-12);
  EXPECT_DOUBLE_EQ(c.spec().distance, 3.0);
  EXPECT_DOUBLE_EQ(c.spec().panX, 0.0);
  c.orbit(0, 1000);
  EXPECT_DOUBLE_EQ(c.spec().elevationDeg, 89.0);
  c.orbit(0, -10000);
  EXPECT_DOUBLE_EQ(c.spec().elevationDeg, -89.0);
  CameraController wrap(start);
  wrap.orbit(-1000, 0);  // 30 + 400 deg: one turn and 70 deg
  EXPECT_NEAR(wrap.spec().azimuthDeg, 70.0, 1e-9);
}

TEST(ViewCamera, ZoomScalesTheDistanceByNineTenthsPerStepWithinLimits) {
  CameraController c(CameraSpec{});
  c.zoom(2);
  EXPECT_NEAR(c.spec().distance, 3.0 * 0.81, 1e-12);
  c.zoom(-3);
  EXPECT_NEAR(c.spec().distance, 3.0 / 0.9, 1e-12);
  c.zoom(100);
  EXPECT_DOUBLE_EQ(c.spec().distance, 1.05);  // just outside the bounding sphere
  c.zoom(-1000);
  EXPECT_DOUBLE_EQ(c.spec().distance, 50.0);
  EXPECT_DOUBLE_EQ(c.spec().azimuthDeg, 30.0);
}

TEST(ViewCamera, PanMovesTheSceneWithThePointer) {
  // The box centre, which the camera looks at, lands on the image centre; after a pan drag it
  // follows the pointer pixel for pixel (in perspective and orthographic views alike).
  const glm::dvec3 lo(0.0), hi(10.0, 6.0, 4.0), centre = 0.5 * (lo + hi);
  const int w = 400, h = 300;
  for (bool ortho : {false, true}) {
    CameraSpec start;
    start.azimuthDeg = 120;
    start.elevationDeg = -35;
    start.distance = 2.5;
    start.fovDeg = 40;
    start.ortho = ortho;
    CameraController c(start);
    const glm::dvec2 before = pixelOf(Camera(c.spec(), lo, hi, w, h), centre);
    EXPECT_NEAR(before.x, 200.0, 1e-9);
    EXPECT_NEAR(before.y, 150.0, 1e-9);
    c.pan(40, -30, h);
    c.pan(-10, 5, h);
    const glm::dvec2 after = pixelOf(Camera(c.spec(), lo, hi, w, h), centre);
    EXPECT_NEAR(after.x, 200.0 + 30.0, 1e-6) << "ortho " << ortho;
    EXPECT_NEAR(after.y, 150.0 - 25.0, 1e-6) << "ortho " << ortho;
    EXPECT_DOUBLE_EQ(c.spec().azimuthDeg, 120.0);
    EXPECT_DOUBLE_EQ(c.spec().distance, 2.5);
  }
}

TEST(ViewCamera, PointerInputPicksPanOrbitAndZoomAndResetRestores) {
  CameraSpec start;
  start.fovDeg = 25;
  start.ortho = true;
  CameraController c(start);
  EXPECT_FALSE(c.apply(PointerInput{}));  // nothing held, nothing turned
  PointerInput hover;
  hover.dx = 50;
  EXPECT_FALSE(c.apply(hover));
  PointerInput drag = hover;
  drag.left = true;
  EXPECT_TRUE(c.apply(drag));
  EXPECT_NEAR(c.spec().azimuthDeg, 10.0, 1e-12);  // 30 - 0.4 * 50
  PointerInput shiftDrag = drag;
  shiftDrag.shift = true;
  shiftDrag.windowHeight = 200;
  EXPECT_TRUE(c.apply(shiftDrag));  // pan, not orbit
  EXPECT_NEAR(c.spec().azimuthDeg, 10.0, 1e-12);
  EXPECT_NEAR(c.spec().panX, -50.0 * 2.0 * 3.0 * std::tan(12.5 * M_PI / 180.0) / 200.0, 1e-12);
  PointerInput middle;
  middle.middle = true;
  middle.dy = 20;
  middle.windowHeight = 200;
  EXPECT_TRUE(c.apply(middle));
  EXPECT_NEAR(c.spec().panY, 20.0 * 2.0 * 3.0 * std::tan(12.5 * M_PI / 180.0) / 200.0, 1e-12);
  PointerInput wheel;
  wheel.scroll = 1;
  EXPECT_TRUE(c.apply(wheel));
  EXPECT_NEAR(c.spec().distance, 2.7, 1e-12);
  // A script's camera takes the angles, distance and pan, not the command line's projection.
  CameraSpec scripted;
  scripted.azimuthDeg = -45;
  scripted.fovDeg = 60;
  scripted.ortho = false;
  c.setView(scripted);
  EXPECT_DOUBLE_EQ(c.spec().azimuthDeg, -45.0);
  EXPECT_DOUBLE_EQ(c.spec().panX, 0.0);
  EXPECT_DOUBLE_EQ(c.spec().fovDeg, 25.0);
  EXPECT_TRUE(c.spec().ortho);
  c.reset();
  EXPECT_DOUBLE_EQ(c.spec().azimuthDeg, 30.0);
  EXPECT_DOUBLE_EQ(c.spec().elevationDeg, 20.0);
  EXPECT_DOUBLE_EQ(c.spec().distance, 3.0);
  EXPECT_DOUBLE_EQ(c.spec().panY, 0.0);
}

TEST(ViewCamera, TheCameraTextIsACommandLineForTheView) {
  CameraController c(CameraSpec{});
  EXPECT_EQ(c.text(), "azimuth=30.0,elevation=20.0,distance=3.000");
  c.orbit(25, 10);
  c.zoom(1);
  c.pan(10, 20, 500);
  CameraSpec parsed;
  parseCamera(c.text(), parsed);
  EXPECT_NEAR(parsed.azimuthDeg, c.spec().azimuthDeg, 0.05);
  EXPECT_NEAR(parsed.elevationDeg, c.spec().elevationDeg, 0.05);
  EXPECT_NEAR(parsed.distance, c.spec().distance, 5e-4);
  EXPECT_NEAR(parsed.panX, c.spec().panX, 5e-4);
  EXPECT_NEAR(parsed.panY, c.spec().panY, 5e-4);
  EXPECT_NE(c.text().find(",panx="), std::string::npos);
}

TEST(Viewer, NoDisplayGivesAClearMessageAndSuggestsRender) {
  Result r = shell("env -u DISPLAY -u WAYLAND_DISPLAY " + std::string(ISOPOINT_EXE) + " view synthetic:sphere,n=16");
  EXPECT_EQ(r.code, 1) << r.output;
  EXPECT_NE(r.output.find("no display"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("isopoint render"), std::string::npos) << r.output;
}

TEST(Viewer, BadScriptFailsNamingTheLineBeforeAnyWindowOpens) {
  fs::path dir = fs::temp_directory_path() / "isopoint_view_bad";
  fs::create_directories(dir);
  std::ofstream(dir / "s.txt") << "wait\nteleport home\n";
  Result r = shell("env -u DISPLAY " + std::string(ISOPOINT_EXE) + " view --script " + (dir / "s.txt").string());
  EXPECT_NE(r.code, 0);
  EXPECT_NE(r.output.find("s.txt:2: unknown action 'teleport'"), std::string::npos) << r.output;
  fs::remove_all(dir);
}

TEST(Viewer, ScriptedScreenshotsMatchRenderAndFollowTheCameraAndIso) {
  if (!haveXvfb()) GTEST_SKIP() << "xvfb-run not installed";
  fs::path dir = fs::temp_directory_path() / "isopoint_view_script";
  fs::remove_all(dir);
  fs::create_directories(dir);
  auto p = [&](const char* name) { return (dir / name).string(); };
  const std::string input = "synthetic:phantom,n=64";
  std::ofstream(p("s.txt")) << "size 128x128\n"
                            << "camera azimuth=30,elevation=20,distance=3\n"
                            << "wait\n"
                            << "screenshot " << p("a.png") << "\n"
                            << "camera azimuth=120,elevation=10,distance=2.5\n"
                            << "screenshot " << p("b.png") << "\n"
                            << "iso -500\n"
                            << "screenshot " << p("c.png") << "\n"
                            << "quit\n";
  Result v = shell(xvfbRun() + std::string(ISOPOINT_EXE) + " view " + input +
                   " --script " + p("s.txt") + " --report " + p("view.json"));
  ASSERT_EQ(v.code, 0) << v.output;
  const std::string render = std::string(ISOPOINT_EXE) + " render " + input + " --size 128x128 --no-count ";
  ASSERT_EQ(shell(render + "--camera azimuth=30,elevation=20,distance=3 -o " + p("ra.png")).code, 0);
  ASSERT_EQ(shell(render + "--camera azimuth=120,elevation=10,distance=2.5 -o " + p("rb.png")).code, 0);
  ASSERT_EQ(shell(render + "--camera azimuth=120,elevation=10,distance=2.5 --iso=-500 -o " + p("rc.png")).code, 0);
  // (a) The refined screenshot is the render: the same renderer, the same tiles of one frame.
  // Threshold: 99.5% of pixels within 2 levels.
  std::printf("exact agreement with render: %.4f %.4f %.4f\n", agreement(p("a.png"), p("ra.png"), 0),
              agreement(p("b.png"), p("rb.png"), 0), agreement(p("c.png"), p("rc.png"), 0));
  EXPECT_GE(agreement(p("a.png"), p("ra.png"), 2), 0.995);
  EXPECT_GE(agreement(p("b.png"), p("rb.png"), 2), 0.995);
  EXPECT_GE(agreement(p("c.png"), p("rc.png"), 2), 0.995);
  // (b) A camera change and an iso change change the picture.
  EXPECT_LT(agreement(p("a.png"), p("b.png"), 16), 0.9);
  EXPECT_LT(agreement(p("b.png"), p("c.png"), 16), 0.95);  // iso -500 shows the skin over the skull at 400 (measured 0.913)
  // The report holds the interactive and refined frame times.
  std::ifstream rep(p("view.json"));
  std::stringstream text;
  text << rep.rdbuf();
  EXPECT_NE(text.str().find("\"interactive_ms_median\""), std::string::npos);
  EXPECT_NE(text.str().find("\"refined_ms_median\""), std::string::npos);
  EXPECT_NE(text.str().find("\"interactive_width\""), std::string::npos) << text.str();
  fs::remove_all(dir);
}

TEST(Viewer, ScriptedScreenshotsOfAPointSceneMatchRender) {
  if (!haveXvfb()) GTEST_SKIP() << "xvfb-run not installed";
  fs::path dir = fs::temp_directory_path() / "isopoint_view_points";
  fs::remove_all(dir);
  fs::create_directories(dir);
  ViewAndRender run = viewAndRender(dir, "synthetic-points:sphere,count=20000",
                                    {"azimuth=40,elevation=25,distance=2.8", "azimuth=160,elevation=-10,distance=2.2"}, "128x128");
  ASSERT_EQ(run.images.size(), 2u);
  // The refined splats are the render's: the same method from the registry, tiles of one frame.
  for (const auto& [view, render] : run.images) {
    std::printf("exact agreement with render: %.4f\n", agreement(view, render, 0));
    EXPECT_GE(agreement(view, render, 2), 0.995) << view;
  }
  // The second camera is closer: the sphere fills more of the picture.
  EXPECT_LT(agreement(run.images[0].first, run.images[1].first, 16), 0.9);
  EXPECT_NE(run.report.find("\"method\": \"points\""), std::string::npos) << run.report;
  EXPECT_NE(run.report.find("\"refined_ms_median\""), std::string::npos) << run.report;
  fs::remove_all(dir);
}

TEST(Viewer, OpensAPointFileAndMatchesRender) {
  if (!haveXvfb()) GTEST_SKIP() << "xvfb-run not installed";
  const std::string data = test::dataDir();
  if (data.empty()) GTEST_SKIP() << "../shared/data is absent (set ISOPOINT_DATA)";
  const std::string kitten = data + "/points/cgal/kitten.xyz";
  if (!fs::exists(kitten)) GTEST_SKIP() << kitten << " is absent";
  fs::path dir = fs::temp_directory_path() / "isopoint_view_kitten";
  fs::remove_all(dir);
  fs::create_directories(dir);
  ViewAndRender run = viewAndRender(dir, kitten, {"azimuth=-60,elevation=30,distance=2.5"}, "160x120");
  ASSERT_EQ(run.images.size(), 1u);
  EXPECT_GE(agreement(run.images[0].first, run.images[0].second, 2), 0.995);
  fs::remove_all(dir);
}

TEST(Viewer, DrawsThePssOfAPointCloudAsRenderDoes) {
  // The point PSS (issue 15) in the viewer, beside SLIM and splats in the panel's method list.
  if (!haveXvfb()) GTEST_SKIP() << "xvfb-run not installed";
  fs::path dir = fs::temp_directory_path() / "isopoint_view_point_pss";
  fs::remove_all(dir);
  fs::create_directories(dir);
  ViewAndRender run = viewAndRender(dir, "synthetic-points:sphere,n=64,radius=20,count=5000", {"azimuth=30,elevation=20,distance=3"},
                                    "160x120", " --method pss");
  ASSERT_EQ(run.images.size(), 1u);
  EXPECT_GE(agreement(run.images[0].first, run.images[0].second, 2), 0.995);
  fs::remove_all(dir);
}

TEST(Viewer, DrawsTheTeapotsBudgetSampledPointsAsRenderDoes) {
  // The spline mode (issue 16) in the viewer: the teapot within the same point budget as render's.
  if (!haveXvfb()) GTEST_SKIP() << "xvfb-run not installed";
  fs::path dir = fs::temp_directory_path() / "isopoint_view_spline";
  fs::remove_all(dir);
  fs::create_directories(dir);
  ViewAndRender run = viewAndRender(dir, "synthetic-patches:teapot", {"azimuth=30,elevation=20,distance=3"}, "160x120",
                                    " --method spline --budget 20000");
  ASSERT_EQ(run.images.size(), 1u);
  EXPECT_GE(agreement(run.images[0].first, run.images[0].second, 2), 0.995);
  EXPECT_NE(run.report.find("\"method\": \"spline\""), std::string::npos) << run.report;
  fs::remove_all(dir);
}

TEST(Viewer, OpensASlimModelAndMatchesRender) {
  // A .slim is a scene of its own: the viewer draws it with the GL stages as render does.
  if (!haveXvfb()) GTEST_SKIP() << "xvfb-run not installed";
  fs::path dir = fs::temp_directory_path() / "isopoint_view_slim";
  fs::remove_all(dir);
  fs::create_directories(dir);
  const std::string model = (dir / "sphere.slim").string();
  Result built = shell(std::string(ISOPOINT_EXE) + " slim build synthetic-points:sphere,n=64,radius=20,count=5000 -o " + model);
  ASSERT_EQ(built.code, 0) << built.output;
  ViewAndRender run = viewAndRender(dir, model, {"azimuth=30,elevation=20,distance=3"}, "160x120");
  ASSERT_EQ(run.images.size(), 1u);
  EXPECT_GE(agreement(run.images[0].first, run.images[0].second, 2), 0.995);
  fs::remove_all(dir);
}

TEST(Viewer, APointSceneRefusesVolumeMethodsAndSurfacesNamingTheLine) {
  if (!haveXvfb()) GTEST_SKIP() << "xvfb-run not installed";
  fs::path dir = fs::temp_directory_path() / "isopoint_view_points_refusals";
  fs::remove_all(dir);
  fs::create_directories(dir);
  const std::string view = xvfbRun() + std::string(ISOPOINT_EXE) +
                           " view synthetic-points:sphere,count=2000 ";
  Result cli = shell(view + "--method raycast");
  EXPECT_EQ(cli.code, 2) << cli.output;  // the command line's: a usage error
  EXPECT_NE(cli.output.find("does not render a points scene; methods that do: pss, points, slim"), std::string::npos) << cli.output;
  std::ofstream(dir / "m.txt") << "size 64x64\nmethod raycast\nwait\n";
  Result method = shell(view + "--script " + (dir / "m.txt").string());
  EXPECT_EQ(method.code, 1) << method.output;
  EXPECT_NE(method.output.find("m.txt:2: "), std::string::npos) << method.output;
  EXPECT_NE(method.output.find("methods that do: pss, points, slim"), std::string::npos) << method.output;
  std::ofstream(dir / "i.txt") << "iso 0.5\n";
  Result iso = shell(view + "--script " + (dir / "i.txt").string());
  EXPECT_EQ(iso.code, 1) << iso.output;
  EXPECT_NE(iso.output.find("i.txt:1: iso applies to volume scenes"), std::string::npos) << iso.output;
  fs::remove_all(dir);
}

TEST(Viewer, IsoOnlyMethodsRefuseGradientSurfacesNamingTheLine) {
  if (!haveXvfb()) GTEST_SKIP() << "xvfb-run not installed";
  fs::path dir = fs::temp_directory_path() / "isopoint_view_iso_only";
  fs::remove_all(dir);
  fs::create_directories(dir);
  const std::string view = xvfbRun() + std::string(ISOPOINT_EXE) +
                           " view synthetic:sphere,n=16 --size 64x64 ";
  Result cli = shell(view + "--method raycast --gradient 0.1");
  EXPECT_EQ(cli.code, 2) << cli.output;
  EXPECT_NE(cli.output.find("renders iso-surfaces only"), std::string::npos) << cli.output;
  std::ofstream(dir / "g.txt") << "method raycast\ngradient 0.2\nwait\n";
  Result gradient = shell(view + "--script " + (dir / "g.txt").string());
  EXPECT_EQ(gradient.code, 1) << gradient.output;
  EXPECT_NE(gradient.output.find("g.txt:2: gradient: method raycast renders iso-surfaces only"), std::string::npos)
      << gradient.output;
  std::ofstream(dir / "m.txt") << "gradient 0.2\nmethod mesh\nwait\n";
  Result method = shell(view + "--script " + (dir / "m.txt").string());
  EXPECT_EQ(method.code, 1) << method.output;
  EXPECT_NE(method.output.find("m.txt:2: method mesh renders iso-surfaces only"), std::string::npos) << method.output;
  fs::remove_all(dir);
}

TEST(Viewer, APatientSpaceVolumeOpensInItsAnteriorViewAndTheViewKeysMatchRender) {
  // Issue 17: an oblique RAS volume (a ball with a bump on its anterior side) opens looking from
  // anterior, `camera view=left` turns it as `render --view left` does, and in a window wide
  // enough for the panel the model is framed right of it.
  if (!haveXvfb()) GTEST_SKIP() << "xvfb-run not installed";
  fs::path dir = fs::temp_directory_path() / "isopoint_view_patient";
  fs::remove_all(dir);
  fs::create_directories(dir);
  auto p = [&](const char* name) { return (dir / name).string(); };
  Grid g;
  g.dims = glm::ivec3(32);
  g.spacing = glm::dvec3(1.5);
  const double a = 0.5;  // radians about z, then the axes as columns
  g.directions = glm::dmat3(std::cos(a), std::sin(a), 0, -std::sin(a), std::cos(a), 0, 0, 0, 1);
  g.space = "RAS";
  g.origin = glm::dvec3(5, -7, 11) - g.directions * glm::dvec3(15.5 * 1.5);
  g.values.resize(g.voxelCount());
  const glm::dvec3 centre(5, -7, 11), bump = centre + glm::dvec3(0, 17, 0);
  for (int k = 0; k < 32; ++k)
    for (int j = 0; j < 32; ++j)
      for (int i = 0; i < 32; ++i) {
        const glm::dvec3 w = g.origin + g.directions * (glm::dvec3(i, j, k) * g.spacing);
        g.values[g.index(i, j, k)] = float(std::max(16.0 - glm::length(w - centre), 5.0 - glm::length(w - bump)));
      }
  g.nominalMin = -20;
  g.nominalMax = 20;
  const std::string input = p("head.nrrd");
  writeNrrdFile(g, input, false);
  std::ofstream(p("s.txt")) << "size 800x400\nwait\nscreenshot " << p("c.png") << "\nsize 128x128\nwait\nscreenshot " << p("a.png")
                            << "\ncamera view=left\nscreenshot " << p("b.png") << "\nquit\n";
  Result v = shell(xvfbRun("1024x768x24") + std::string(ISOPOINT_EXE) + " view " + input + " --iso 0 --script " +
                   p("s.txt") + " --report " + p("view.json"));
  ASSERT_EQ(v.code, 0) << v.output;
  const std::string render = std::string(ISOPOINT_EXE) + " render " + input + " --iso 0 --size 128x128 --no-count ";
  ASSERT_EQ(shell(render + "-o " + p("ra.png")).code, 0);
  ASSERT_EQ(shell(render + "--view left -o " + p("rb.png")).code, 0);
  ASSERT_EQ(shell(render + "--view posterior -o " + p("rp.png")).code, 0);
  EXPECT_GE(agreement(p("a.png"), p("ra.png"), 2), 0.995);
  EXPECT_GE(agreement(p("b.png"), p("rb.png"), 2), 0.995);
  EXPECT_LT(agreement(p("a.png"), p("rp.png"), 2), 0.98);  // the default is not the posterior view
  EXPECT_NE(readText(p("view.json")).find("view=left"), std::string::npos) << readText(p("view.json"));
  // The wide window: every lit pixel right of the panel, the model's centre right of the window's.
  int w = 0, h = 0;
  const std::vector<unsigned char> c = readRgba(p("c.png"), w, h);
  ASSERT_EQ(w, 800);
  double sumX = 0;
  std::size_t lit = 0, underPanel = 0;
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const unsigned char* px = &c[(std::size_t(y) * w + x) * 4];
      if (std::max({px[0], px[1], px[2]}) < 40) continue;
      ++lit, sumX += x;
      underPanel += x < kPanelRightPx;
    }
  ASSERT_GT(lit, 5000u);
  EXPECT_EQ(underPanel, 0u);
  EXPECT_NEAR(sumX / double(lit), kPanelRightPx + 0.5 * (800 - kPanelRightPx), 30.0);
  fs::remove_all(dir);
}

TEST(Viewer, ScriptedSurfacesCompositeAsRenderDoes) {
  // Issue 17: `surface` actions layer iso-surfaces; the refined frame is `render --surface`'s image.
  if (!haveXvfb()) GTEST_SKIP() << "xvfb-run not installed";
  fs::path dir = fs::temp_directory_path() / "isopoint_view_surfaces";
  fs::remove_all(dir);
  fs::create_directories(dir);
  auto p = [&](const char* name) { return (dir / name).string(); };
  const std::string input = "synthetic:phantom,n=64";
  std::ofstream(p("s.txt")) << "size 128x128\nsurface iso=-500,colour=#e0b090,opacity=0.35\nsurface iso=400\nwait\nscreenshot " << p("a.png")
                            << "\nsurface clear\nwait\nscreenshot " << p("b.png") << "\nquit\n";
  Result v = shell(xvfbRun() + std::string(ISOPOINT_EXE) + " view " + input + " --script " + p("s.txt"));
  ASSERT_EQ(v.code, 0) << v.output;
  const std::string render = std::string(ISOPOINT_EXE) + " render " + input + " --size 128x128 --no-count ";
  ASSERT_EQ(shell(render + "--surface iso=-500,colour=#e0b090,opacity=0.35 --surface iso=400 -o " + p("ra.png")).code, 0);
  ASSERT_EQ(shell(render + "--iso=-500 -o " + p("rb.png")).code, 0);  // clear keeps the first surface, alone
  EXPECT_GE(agreement(p("a.png"), p("ra.png"), 2), 0.995);
  EXPECT_GE(agreement(p("b.png"), p("rb.png"), 2), 0.995);
  EXPECT_LT(agreement(p("a.png"), p("b.png"), 8), 0.9);
  fs::remove_all(dir);
}

TEST(Viewer, ColourByValueShadesTheRefinedFrameAsRenderDoes) {
  if (!haveXvfb()) GTEST_SKIP() << "xvfb-run not installed";
  fs::path dir = fs::temp_directory_path() / "isopoint_view_value";
  fs::remove_all(dir);
  fs::create_directories(dir);
  auto p = [&](const char* name) { return (dir / name).string(); };
  const std::string input = "synthetic:phantom,n=48";
  const std::string colour = " --colour value --colour-map magma --colour-depth 4 --colour-range=-100,1000 ";
  std::ofstream(p("s.txt")) << "size 96x96\nwait\nscreenshot " << p("a.png") << "\nquit\n";
  Result v = shell(xvfbRun() + std::string(ISOPOINT_EXE) + " view " + input + colour + "--script " + p("s.txt"));
  ASSERT_EQ(v.code, 0) << v.output;
  const std::string render = std::string(ISOPOINT_EXE) + " render " + input + " --size 96x96 --no-count ";
  ASSERT_EQ(shell(render + colour + "-o " + p("ra.png")).code, 0);
  ASSERT_EQ(shell(render + "-o " + p("rb.png")).code, 0);
  EXPECT_GE(agreement(p("a.png"), p("ra.png"), 2), 0.995);
  EXPECT_LT(agreement(p("a.png"), p("rb.png"), 8), 0.9);  // the colours are not the bone's
  fs::remove_all(dir);
}

TEST(Viewer, TheVolumesSlimCanDrawWhileMovingAndThePssRefines) {
  // Issue 14: --interactive-method slim fits the volume's SLIM once and draws it while the view
  // moves; the refined frame is still the PSS's (render's image).
  if (!haveXvfb()) GTEST_SKIP() << "xvfb-run not installed";
  fs::path dir = fs::temp_directory_path() / "isopoint_view_slim_moving";
  fs::remove_all(dir);
  fs::create_directories(dir);
  auto p = [&](const char* name) { return (dir / name).string(); };
  std::ofstream(p("s.txt")) << "size 96x96\nwait\nscreenshot " << p("a.png") << "\nquit\n";
  Result v = shell(xvfbRun() + std::string(ISOPOINT_EXE) +
                   " view synthetic:sphere,n=32 --interactive-method slim --script " + p("s.txt") + " --report " + p("view.json"));
  ASSERT_EQ(v.code, 0) << v.output;
  ASSERT_EQ(shell(std::string(ISOPOINT_EXE) + " render synthetic:sphere,n=32 --size 96x96 --no-count -o " + p("ra.png")).code, 0);
  EXPECT_GE(agreement(p("a.png"), p("ra.png"), 2), 0.995);
  EXPECT_NE(readText(p("view.json")).find("\"interactive_method\": \"slim\""), std::string::npos) << readText(p("view.json"));
  Result bad = shell(xvfbRun() + std::string(ISOPOINT_EXE) +
                     " view synthetic:sphere,n=32 --interactive-method spline --script " + p("s.txt"));
  EXPECT_EQ(bad.code, 2) << bad.output;
  EXPECT_NE(bad.output.find("--interactive-method spline"), std::string::npos) << bad.output;
  fs::remove_all(dir);
}

TEST(Viewer, CompareDrawsTheSecondMethodOnTheRightHalf) {
  // Issue 15: a point cloud's PSS beside its SLIM in one window: the left half of the refined frame
  // is `render --method pss`, the right half `render --method slim`, with the same camera.
  if (!haveXvfb()) GTEST_SKIP() << "xvfb-run not installed";
  fs::path dir = fs::temp_directory_path() / "isopoint_view_compare";
  fs::remove_all(dir);
  fs::create_directories(dir);
  auto p = [&](const char* name) { return (dir / name).string(); };
  const std::string input = "synthetic-points:sphere,n=64,radius=20,count=5000,sigma=0.05";
  std::ofstream(p("s.txt")) << "size 128x96\nwait\nscreenshot " << p("a.png") << "\nquit\n";
  Result v = shell(xvfbRun() + std::string(ISOPOINT_EXE) + " view " + input + " --method pss --compare slim --script " + p("s.txt"));
  ASSERT_EQ(v.code, 0) << v.output;
  const std::string render = std::string(ISOPOINT_EXE) + " render " + input + " --size 128x96 --no-count ";
  ASSERT_EQ(shell(render + "--method pss -o " + p("left.png")).code, 0);
  ASSERT_EQ(shell(render + "--method slim -o " + p("right.png")).code, 0);
  int w = 0, h = 0, wl = 0, hl = 0, wr = 0, hr = 0;
  const auto a = readRgba(p("a.png"), w, h), l = readRgba(p("left.png"), wl, hl), r = readRgba(p("right.png"), wr, hr);
  ASSERT_EQ(w, 128);
  ASSERT_EQ(wl, 128);
  ASSERT_EQ(wr, 128);
  std::size_t leftSame = 0, rightSame = 0, leftCount = 0, rightCount = 0, halvesDiffer = 0;
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      if (x == 64) continue;  // the divider
      const std::size_t i = (std::size_t(y) * w + x) * 4;
      int dl = 0, dr = 0, lr = 0;
      for (int c = 0; c < 3; ++c) {
        dl = std::max(dl, std::abs(int(a[i + c]) - int(l[i + c])));
        dr = std::max(dr, std::abs(int(a[i + c]) - int(r[i + c])));
        lr = std::max(lr, std::abs(int(l[i + c]) - int(r[i + c])));
      }
      if (x < 64) ++leftCount, leftSame += dl <= 2;
      else ++rightCount, rightSame += dr <= 2;
      halvesDiffer += lr > 2;
    }
  EXPECT_GE(double(leftSame), 0.995 * double(leftCount));
  EXPECT_GE(double(rightSame), 0.995 * double(rightCount));
  EXPECT_GT(halvesDiffer, 50u);  // the two methods' images differ, so the halves are told apart
  Result bad = shell(xvfbRun() + std::string(ISOPOINT_EXE) + " view " + input + " --compare raycast --script " + p("s.txt"));
  EXPECT_EQ(bad.code, 2) << bad.output;
  EXPECT_NE(bad.output.find("methods that do"), std::string::npos) << bad.output;
  fs::remove_all(dir);
}
