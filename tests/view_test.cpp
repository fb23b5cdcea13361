// The desktop viewer: its script language, and `isopoint view --script` under Xvfb against
// `isopoint render` with the same camera and parameters.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <OpenImageIO/imageio.h>

#include "app/view_script.h"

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
      "\n"
      "wait\n"
      "screenshot out/a.png\n"
      "quit\n",
      "fig.txt");
  ASSERT_EQ(actions.size(), 9u);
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
  EXPECT_EQ(actions[7].text, "out/a.png");
  EXPECT_EQ(actions[8].kind, ViewAction::Kind::Quit);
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
                            << "iso 150\n"
                            << "screenshot " << p("c.png") << "\n"
                            << "quit\n";
  Result v = shell("xvfb-run -a -s '-screen 0 640x480x24' " + std::string(ISOPOINT_EXE) + " view " + input +
                   " --script " + p("s.txt") + " --report " + p("view.json"));
  ASSERT_EQ(v.code, 0) << v.output;
  const std::string render = std::string(ISOPOINT_EXE) + " render " + input + " --size 128x128 --no-count ";
  ASSERT_EQ(shell(render + "--camera azimuth=30,elevation=20,distance=3 -o " + p("ra.png")).code, 0);
  ASSERT_EQ(shell(render + "--camera azimuth=120,elevation=10,distance=2.5 -o " + p("rb.png")).code, 0);
  ASSERT_EQ(shell(render + "--camera azimuth=120,elevation=10,distance=2.5 --iso 150 -o " + p("rc.png")).code, 0);
  // (a) The refined screenshot is the render: the same renderer, the same tiles of one frame.
  // Threshold: 99.5% of pixels within 2 levels.
  std::printf("exact agreement with render: %.4f %.4f %.4f\n", agreement(p("a.png"), p("ra.png"), 0),
              agreement(p("b.png"), p("rb.png"), 0), agreement(p("c.png"), p("rc.png"), 0));
  EXPECT_GE(agreement(p("a.png"), p("ra.png"), 2), 0.995);
  EXPECT_GE(agreement(p("b.png"), p("rb.png"), 2), 0.995);
  EXPECT_GE(agreement(p("c.png"), p("rc.png"), 2), 0.995);
  // (b) A camera change and an iso change change the picture.
  EXPECT_LT(agreement(p("a.png"), p("b.png"), 16), 0.9);
  EXPECT_LT(agreement(p("b.png"), p("c.png"), 16), 0.97);
  // The report holds the interactive and refined frame times.
  std::ifstream rep(p("view.json"));
  std::stringstream text;
  text << rep.rdbuf();
  EXPECT_NE(text.str().find("\"interactive_ms_median\""), std::string::npos);
  EXPECT_NE(text.str().find("\"refined_ms_median\""), std::string::npos);
  EXPECT_NE(text.str().find("\"interactive_width\""), std::string::npos) << text.str();
  fs::remove_all(dir);
}
