// The isopoint executable as a user meets it: exit codes, messages, files written or not.
#include <gtest/gtest.h>

#include <sys/wait.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <cmath>
#include <set>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include <sys/stat.h>

#include <OpenImageIO/imageio.h>

namespace fs = std::filesystem;

namespace {

struct Result {
  int code;
  std::string output;  // stdout and stderr
};

Result run(const std::string& args) {
  std::string cmd = std::string(ISOPOINT_EXE) + " " + args + " 2>&1";
  FILE* p = popen(cmd.c_str(), "r");
  std::string out;
  char buf[4096];
  while (std::size_t n = fread(buf, 1, sizeof buf, p)) out.append(buf, n);
  int status = pclose(p);
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, out};
}

class Cli : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("isopoint_cli_" + std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string path(const std::string& name) const { return (dir_ / name).string(); }
  std::string write(const std::string& name, const std::string& bytes) const {
    std::ofstream(path(name), std::ios::binary) << bytes;
    return path(name);
  }
  std::size_t fileCount() const { return std::size_t(std::distance(fs::directory_iterator(dir_), fs::directory_iterator())); }
  fs::path dir_;
};

std::string slurp(const std::string& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

}  // namespace

TEST_F(Cli, MissingFileFailsNamingItAndWritesNothing) {
  std::string out = path("out.png");
  Result r = run(path("nope.nrrd") + " -o " + out);  // no subcommand: usage error
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("subcommand"), std::string::npos) << r.output;
  r = run("render " + path("nope.nrrd") + " -o " + out + " --report " + path("r.json"));
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.output.find(path("nope.nrrd")), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("no such file"), std::string::npos) << r.output;
  EXPECT_EQ(fileCount(), 0u);
}

TEST_F(Cli, TruncatedRawAndBadDimsAndUnknownTypeFail) {
  std::string raw = write("v.raw", std::string(1000, '\1'));
  // Bad input names the file and the reason and exits 1; a malformed option is a usage error
  // (exit 2) naming the option.
  struct Case {
    std::string opts;
    int code;
    std::string named, reason;
  };
  for (const Case& c : {Case{"--dims 10,10,11 --type u8", 1, raw, "truncated"},
                        Case{"--dims 10,10,5 --type u8", 1, raw, "do not match"},
                        Case{"--dims 10,10,10 --type u9", 1, raw, "unknown voxel type 'u9'"},
                        Case{"--dims 10,10 --type u8", 2, "--dims", "X,Y,Z"}}) {
    Result r = run("render " + raw + " " + c.opts + " -o " + path("o.png"));
    EXPECT_EQ(r.code, c.code) << c.opts << ": " << r.output;
    EXPECT_NE(r.output.find(c.named), std::string::npos) << c.opts << ": " << r.output;
    EXPECT_NE(r.output.find(c.reason), std::string::npos) << c.opts << ": " << r.output;
    EXPECT_FALSE(fs::exists(path("o.png"))) << c.opts;
  }
}

TEST_F(Cli, MalformedNrrdFailsWithItsReason) {
  std::string bad = write("bad.nrrd", "NRRD0004\ntype: uchar\ndimension: 3\n\n");
  Result r = run("render " + bad + " -o " + path("o.exr"));
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.output.find("bad.nrrd"), std::string::npos);
  EXPECT_NE(r.output.find("missing 'sizes'"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(path("o.exr")));
}

TEST_F(Cli, UnknownOptionsAndSpecKeysAreErrors) {
  // Usage errors exit 2 naming what is wrong: an unknown option, a value outside an option's set.
  Result u = run("render synthetic:sphere --wobble 3 -o " + path("o.png"));
  EXPECT_EQ(u.code, 2) << u.output;
  EXPECT_NE(u.output.find("--wobble"), std::string::npos) << u.output;
  Result v = run("render synthetic:sphere --colour red -o " + path("o.png"));
  EXPECT_EQ(v.code, 2) << v.output;
  EXPECT_NE(v.output.find("--colour"), std::string::npos) << v.output;
  EXPECT_FALSE(fs::exists(path("o.png")));
  EXPECT_EQ(run("render --help").code, 0);
  Result r = run("render synthetic:sphere,wobble=1 -o " + path("o.png"));
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.output.find("unknown key 'wobble'"), std::string::npos);
  EXPECT_FALSE(fs::exists(path("o.png")));
}

TEST_F(Cli, IsoOutsideTheRangeGivesAnEmptyImageAndAMessage) {
  Result r = run("render synthetic:sphere,n=24 --iso 5 --size 32x32 -o " + path("e.png") + " --report " + path("e.json"));
  EXPECT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("outside the value range"), std::string::npos);
  ASSERT_TRUE(fs::exists(path("e.png")));
  EXPECT_NE(slurp(path("e.json")).find("\"hit_pixels\": 0"), std::string::npos);
}

TEST_F(Cli, ReportHasTheDocumentedFieldsAndExrTheChannels) {
  Result r = run("render synthetic:sphere,n=32 --size 48x40 --method predictor -o " + path("s.exr") + " --report " + path("s.json"));
  ASSERT_EQ(r.code, 0) << r.output;
  std::string json = slurp(path("s.json"));
  for (const char* key : {"\"method\": \"predictor\"", "\"backend\": \"gpu\"", "\"width\": 48", "\"height\": 40",
                          "\"timings_ms\"", "\"load\"", "\"fields\"", "\"upload\"", "\"extract\"", "\"shade\"", "\"total\"",
                          "\"fragments\"", "\"candidates\"", "\"projected\"", "\"hits\"", "\"hit_pixels\"", "\"nan_pixels\": 0",
                          "\"error\"", "\"rms_vox\"", "\"p95_vox\"", "\"max_vox\"", "\"normal_mean_deg\"", "\"coverage\"",
                          "\"false_hit_rate\""})
    EXPECT_NE(json.find(key), std::string::npos) << key;
  auto in = OIIO::ImageInput::open(path("s.exr"));
  ASSERT_TRUE(in);
  const OIIO::ImageSpec& spec = in->spec();
  EXPECT_EQ(spec.width, 48);
  EXPECT_EQ(spec.height, 40);
  std::vector<std::string> want = {"R", "G", "B", "A", "Z", "N.x", "N.y", "N.z", "P.x", "P.y", "P.z"};
  for (const std::string& c : want)
    EXPECT_NE(std::find(spec.channelnames.begin(), spec.channelnames.end(), c), spec.channelnames.end()) << c;
  std::vector<float> px(std::size_t(spec.width) * spec.height * spec.nchannels);
  ASSERT_TRUE(in->read_image(0, 0, 0, spec.nchannels, OIIO::TypeDesc::FLOAT, px.data()));
  auto ch = [&](const std::string& n) {
    return int(std::find(spec.channelnames.begin(), spec.channelnames.end(), n) - spec.channelnames.begin());
  };
  // The centre pixel hits the sphere (radius 32/3 about 15.5): P lies on it, A = 1.
  std::size_t centre = (std::size_t(20) * 48 + 24) * spec.nchannels;
  EXPECT_EQ(px[centre + ch("A")], 1.0f);
  double dx = px[centre + ch("P.x")] - 15.5, dy = px[centre + ch("P.y")] - 15.5, dz = px[centre + ch("P.z")] - 15.5;
  const double radius = std::sqrt(dx * dx + dy * dy + dz * dz);
  EXPECT_NEAR(radius, 32.0 / 3.0, 0.1);
  // The default camera: azimuth 30, elevation 20, at the distance that fits the bounding sphere
  // (the box 0..31 has radius 31 sqrt(3) / 2) in the image: 1 / sin(15 deg) radii for the default
  // 30 deg fov, the height binding at 48x40. The centre pixel's ray runs (almost) through the
  // centre, so its eye-space depth is that distance less the sphere's radius, and the normal is
  // the outward radial direction, which faces the eye.
  const double deg = M_PI / 180, eyeDistance = 31 * std::sqrt(3.0) / 2 / std::sin(15 * deg);
  const double toEye[3] = {std::cos(20 * deg) * std::sin(30 * deg), -std::cos(20 * deg) * std::cos(30 * deg), std::sin(20 * deg)};
  EXPECT_NEAR(px[centre + ch("Z")], eyeDistance - 32.0 / 3.0, 0.2);
  const double n[3] = {px[centre + ch("N.x")], px[centre + ch("N.y")], px[centre + ch("N.z")]};
  EXPECT_NEAR(std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]), 1.0, 1e-3);
  EXPECT_GT((n[0] * dx + n[1] * dy + n[2] * dz) / radius, 0.995) << "the normal is not the sphere's";
  EXPECT_GT(n[0] * toEye[0] + n[1] * toEye[1] + n[2] * toEye[2], 0.99) << "the normal does not face the viewer";
  EXPECT_EQ(px[ch("A")], 0.0f);  // the corner misses
}

TEST_F(Cli, RangeScalesTauAndIsReported) {
  Result r = run("render synthetic:sphere,n=24 --size 24x24 --backend cpu --range 0,2 --report " + path("r.json"));
  ASSERT_EQ(r.code, 0) << r.output;
  std::string json = slurp(path("r.json"));
  EXPECT_NE(json.find("\"threshold\": 0.7"), std::string::npos) << json;  // tau 0.35 of a range of 2
  Result bad = run("render synthetic:sphere --range 2,1 -o " + path("bad.png"));
  EXPECT_EQ(bad.code, 2) << bad.output;
  EXPECT_NE(bad.output.find("--range"), std::string::npos) << bad.output;
  EXPECT_FALSE(fs::exists(path("bad.png")));
}

TEST_F(Cli, DefaultRendersTheDemoPhantom) {
  Result r = run("render --size 64x64 --method predictor -o " + path("demo.png"));
  ASSERT_EQ(r.code, 0) << r.output;
  auto in = OIIO::ImageInput::open(path("demo.png"));
  ASSERT_TRUE(in);
  std::vector<unsigned char> px(64 * 64 * 3);
  ASSERT_TRUE(in->read_image(0, 0, 0, 3, OIIO::TypeDesc::UINT8, px.data()));
  int lit = 0;
  for (std::size_t i = 0; i < px.size(); i += 3) lit += px[i] > 60;
  EXPECT_GT(lit, 64 * 64 / 8);  // the skull fills a good part of the frame (the whole bounding sphere is framed)
}

TEST_F(Cli, BenchWritesFourFilesWithFiniteRecordsAndEveryMethodInThePlot) {
  Result r = run("bench --suite quick --size 32x32 --frames 2 --out " + path("bench"));
  ASSERT_EQ(r.code, 0) << r.output;
  for (const char* f : {"bench.json", "bench.csv", "bench.md", "bench.png"}) EXPECT_TRUE(fs::exists(path("bench/") + f)) << f;
  std::istringstream csv(slurp(path("bench/bench.csv")));
  std::string line;
  std::getline(csv, line);
  EXPECT_EQ(line.rfind("input,variant,method,", 0), 0u);
  std::set<std::string> variants;
  int rows = 0;
  while (std::getline(csv, line)) {
    // The first field is quoted (synthetic specs hold commas).
    ASSERT_EQ(line[0], '"') << line;
    std::size_t close = line.find('"', 1);
    std::vector<std::string> cells = {line.substr(1, close - 1)};
    std::stringstream ss(line.substr(close + 2));
    for (std::string c; std::getline(ss, c, ',');) cells.push_back(c);
    ASSERT_GE(cells.size(), 14u) << line;
    ++rows;
    variants.insert(cells[1]);
    for (int i : {5, 6, 7}) EXPECT_TRUE(std::isfinite(std::stod(cells[i]))) << line;
    // the phantom and the patch sets have no analytic truth
    bool truth = cells[0].find("phantom") == std::string::npos && cells[0].find("patches") == std::string::npos;
    for (int i : {8, 9, 10, 11, 12, 13}) EXPECT_EQ(std::isfinite(std::stod(cells[i])), truth) << line;
  }
  EXPECT_GE(rows, 20);
  EXPECT_EQ(variants,
            (std::set<std::string>{"pss", "predictor", "pss-box", "pss-paper", "pss-slices", "raycast", "raycast-smooth", "mesh", "slim",
                                   "points", "point-pss", "spline", "tessellate"}));
  std::string json = slurp(path("bench/bench.json"));
  EXPECT_NE(json.find("\"gl_renderer\""), std::string::npos);
  EXPECT_NE(json.find("\"machine\""), std::string::npos);
  // Every series' colour covers more than its legend marker: its points are on the plot.
  auto in = OIIO::ImageInput::open(path("bench/bench.png"));
  ASSERT_TRUE(in);
  int w = in->spec().width, h = in->spec().height;
  std::vector<unsigned char> px(std::size_t(w) * h * 3);
  ASSERT_TRUE(in->read_image(0, 0, 0, 3, OIIO::TypeDesc::UINT8, px.data()));
  const int colours[7][3] = {{31, 120, 181}, {255, 128, 13}, {43, 161, 43}, {214, 38, 41}, {148, 102, 189}, {140, 87, 74},
                             {227, 120, 194}};
  for (const auto& c : colours) {
    int count = 0;
    for (std::size_t i = 0; i < px.size(); i += 3)
      count += std::abs(px[i] - c[0]) < 4 && std::abs(px[i + 1] - c[1]) < 4 && std::abs(px[i + 2] - c[2]) < 4;
    EXPECT_GT(count, 150) << c[0] << "," << c[1] << "," << c[2];
  }
}

TEST_F(Cli, InfoOnAPointFileGivesCountBoundsPropertiesAndNormals) {
  // A cloud written here, with its expected answers computed here.
  write("c.ply", "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
                 "property float nx\nproperty float ny\nproperty float nz\nend_header\n"
                 "1 2 3 0 0 1\n-4 0.5 7 0 1 0\n2 -6 1 1 0 0\n");
  Result r = run("info " + path("c.ply"));
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("points       3"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("normals      yes"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("bounds       (-4, -6, 1) to (2, 2, 7) mm"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("x float32"), std::string::npos) << r.output;
  const std::string bunny = std::string(ISOPOINT_TEST_DATA) + "/points/bunny/bun_zipper.ply";
  if (!fs::exists(bunny)) GTEST_SKIP() << "../shared/data is absent: the bunny part skipped";
  r = run("info " + bunny);
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("points       35947"), std::string::npos) << r.output;  // MANIFEST.md
  EXPECT_NE(r.output.find("normals      no"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("bounds       ("), std::string::npos) << r.output;
}

TEST_F(Cli, PointScenesRenderWithTheirDefaultMethodAndRefuseVolumeMethods) {
  const std::string report = path("r.json"), image = path("p.png");
  Result r = run("render synthetic-points:sphere,count=5000 --size 64x64 -o " + image + " --report " + report);
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_TRUE(fs::exists(image));
  const std::string json = slurp(report);
  EXPECT_NE(json.find("\"method\": \"points\""), std::string::npos) << json;
  EXPECT_NE(json.find("\"scene\": \"points\""), std::string::npos) << json;
  EXPECT_NE(json.find("\"points\": 5000"), std::string::npos) << json;
  fs::remove(image);
  r = run("render synthetic-points:sphere,count=500 --method raycast -o " + image);
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("methods that do: pss, points, slim"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(image));
  r = run("render synthetic:sphere,n=16 --method points -o " + image);
  EXPECT_EQ(r.code, 2) << r.output;
  EXPECT_NE(r.output.find("predictor, pss, raycast, mesh"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(image));
}

TEST_F(Cli, HostilePointFilesFailNamingTheFileAndWriteNothing) {
  const std::string image = path("out.png");
  struct Case {
    std::string name, bytes, reason;
  };
  const std::vector<Case> cases = {
      {"lying.ply", "ply\nformat binary_little_endian 1.0\nelement vertex 1099511627776\nproperty float x\nproperty float y\n"
                    "property float z\nend_header\n0123456789ab", "truncated or a lying count"},
      {"noend.ply", "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\n", "no end_header"},
      {"columns.xyz", "1 2 3\n4 5 6 7\n", "columns"},
      {"nan.xyz", "1 2 3\nnan 1 1\n", "line 2"},
  };
  for (const Case& c : cases) {
    const std::string file = write(c.name, c.bytes);
    Result r = run("render " + file + " -o " + image);
    EXPECT_EQ(r.code, 1) << c.name << ": " << r.output;
    EXPECT_NE(r.output.find(file), std::string::npos) << c.name << ": " << r.output;
    EXPECT_NE(r.output.find(c.reason), std::string::npos) << c.name << ": " << r.output;
    EXPECT_FALSE(fs::exists(image)) << c.name;
  }
  // A FIFO named like a point file: refused at once, never opened for reading.
  const std::string fifo = path("pipe.ply");
  ASSERT_EQ(mkfifo(fifo.c_str(), 0600), 0);
  Result r = run("info " + fifo);
  EXPECT_EQ(r.code, 1) << r.output;
  EXPECT_NE(r.output.find("not a regular file"), std::string::npos) << r.output;
}

TEST_F(Cli, AnInstalledTreeRendersAfterItIsMovedWithItsOwnShaders) {
  const fs::path first = dir_ / "prefix", moved = dir_ / "elsewhere";
  const std::string install = std::string(ISOPOINT_CMAKE) + " --install " + ISOPOINT_BUILD_DIR + " --prefix " + first.string() + " > /dev/null 2>&1";
  ASSERT_EQ(std::system(install.c_str()), 0);
  fs::rename(first, moved);
  const std::string report = path("r.json");
  const std::string cmd = "env -u ISOPOINT_SHARE " + (moved / "bin" / "isopoint").string() +
                          " render synthetic:sphere,n=16 --size 32x32 --report " + report + " > /dev/null 2>&1";
  ASSERT_EQ(std::system(cmd.c_str()), 0);
  const std::string json = slurp(report);
  EXPECT_NE(json.find("\"shaders\": \"" + (moved / "share" / "isopoint" / "shaders").string() + "\""), std::string::npos) << json;
  EXPECT_NE(json.find("\"hit_pixels\": "), std::string::npos);
  // The VDB and DICOM readers' worker program is installed where isopoint looks for it, and its
  // libraries load from there: run bare, it only says what it is, with the usage status.
  const std::string reader = (moved / "libexec" / "isopoint" / "isopoint-reader").string() + " > /dev/null 2>&1";
  const int status = std::system(reader.c_str());
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 2);
}

TEST_F(Cli, PatchFilesRenderAndBadOnesFailNamingTheFileAndWritingNothing) {
  // Issue 16: the teapot is the spline mode's default; info reads a patch file; patch counts that
  // lie, NaN control points, truncated files and an unknown RIB basis exit 1 with the file and the
  // reason, and nothing is written.
  Result r = run("render --method spline --size 96x96 -o " + path("teapot.png") + " --report " + path("teapot.json"));
  ASSERT_EQ(r.code, 0) << r.output;
  const std::string report = slurp(path("teapot.json"));
  EXPECT_NE(report.find("\"input\": \"synthetic-patches:teapot\""), std::string::npos) << report;
  EXPECT_NE(report.find("\"patches\": 32"), std::string::npos) << report;
  const std::string bpt = write("one.bpt", "1\n1 1\n0 0 0\n0 1 0\n1 0 0\n1 1 0\n");
  r = run("info " + bpt);
  ASSERT_EQ(r.code, 0) << r.output;
  EXPECT_NE(r.output.find("patches      1 (degree up to 1 x 1, 4 control points)"), std::string::npos) << r.output;
  r = run("render " + bpt + " --method raycast -o " + path("x.png"));
  EXPECT_EQ(r.code, 2) << r.output;  // a volume method on patches: a usage error naming the ones that work
  EXPECT_NE(r.output.find("spline, tessellate"), std::string::npos) << r.output;
  fs::remove(path("teapot.png")), fs::remove(path("teapot.json"));
  const std::vector<std::pair<std::string, std::string>> bad = {
      {"lies.bpt", "1000000\n3 3\n0 0 0\n"},
      {"nan.bpt", "1\n1 1\n0 0 0\n0 1 0\n1 0 nan\n1 1 0\n"},
      {"short.bpt", "1\n1 1\n0 0 0\n0 1 0\n1 0"},
      {"basis.rib", "Basis \"bspline\" 1 \"bspline\" 1\nPatch \"bilinear\" \"P\" [0 0 0 1 0 0 0 1 0 1 1 0]\n"}};
  for (const auto& [name, bytes] : bad) {
    SCOPED_TRACE(name);
    const std::string file = write(name, bytes);
    r = run("render " + file + " -o " + path("out.png") + " --report " + path("out.json"));
    EXPECT_EQ(r.code, 1) << r.output;
    EXPECT_NE(r.output.find(file), std::string::npos) << r.output;
    EXPECT_FALSE(fs::exists(path("out.png")));
    EXPECT_FALSE(fs::exists(path("out.json")));
  }
  EXPECT_EQ(fileCount(), 1u + bad.size());  // the one good file and the bad ones, nothing else
}

TEST_F(Cli, ViewsSurfacesAndColoursFromTheCommandLineAndTheirErrors) {
  // Issue 17. The issue's cropping example: a cube filling its box, at the default (fitted)
  // distance, has no hit pixel on the image border.
  Result r = run("render synthetic:cube,n=32,a=15.5 --size 128x128 -o " + path("cube.exr"));
  ASSERT_EQ(r.code, 0) << r.output;
  {
    auto in = OIIO::ImageInput::open(path("cube.exr"));
    ASSERT_TRUE(in);
    const OIIO::ImageSpec& spec = in->spec();
    std::vector<float> px(std::size_t(spec.width) * spec.height * spec.nchannels);
    ASSERT_TRUE(in->read_image(0, 0, 0, spec.nchannels, OIIO::TypeDesc::FLOAT, px.data()));
    int border = 0, hits = 0;
    for (int y = 0; y < 128; ++y)
      for (int x = 0; x < 128; ++x) {
        const bool hit = px[(std::size_t(y) * 128 + x) * spec.nchannels + 3] > 0.5f;
        hits += hit;
        border += hit && (x == 0 || y == 0 || x == 127 || y == 127);
      }
    EXPECT_GT(hits, 2000);
    EXPECT_EQ(border, 0);
  }
  // Two surfaces, a named view, colour by value with a bar, the marker: the report lists them.
  r = run("render synthetic:phantom,n=48 --size 96x96 --view left --surface iso=-500,colour=#e0b090,opacity=0.35 "
          "--surface iso=400 --orientation-marker -o " + path("two.png") + " --report " + path("two.json"));
  ASSERT_EQ(r.code, 0) << r.output;
  std::string json = slurp(path("two.json"));
  for (const char* key : {"\"view\": \"left\"", "\"surfaces\"", "\"colour\": \"#e0b090\"", "\"opacity\": 0.35", "\"iso\": 400", "\"eye\""})
    EXPECT_NE(json.find(key), std::string::npos) << key << "\n" << json;
  r = run("render synthetic:sphere,n=24 --size 64x64 --colour value --colour-map magma --colour-range 0,1 --colour-bar -o " +
          path("v.png") + " --report " + path("v.json"));
  ASSERT_EQ(r.code, 0) << r.output;
  json = slurp(path("v.json"));
  EXPECT_NE(json.find("\"map\": \"magma\""), std::string::npos) << json;
  fs::remove(path("cube.exr")), fs::remove(path("two.png")), fs::remove(path("two.json")), fs::remove(path("v.png")), fs::remove(path("v.json"));
  // Usage errors exit 2, missing or malformed files 1 naming them; nothing is written either way.
  const std::string table = write("bad_table.txt", "1 skull 300 0 0\n");
  struct Bad {
    std::string args;
    int code;
    std::string says;  // what the message must name: the option and its reason, or the file
  };
  const std::vector<Bad> bad = {
      {"--surface opacity=0.5", 2, "--surface needs iso=V"},
      {"--surface iso=1,opacity=2", 2, "--surface opacity must lie in [0, 1]"},
      {"--surface iso=1,colour=#12345", 2, "colour '#12345' is not #rrggbb"},
      {"--surface iso=1 --iso 2", 2, "drop --iso"},
      {"--colour-bar", 2, "--colour-bar applies to --colour value"},
      {"--view front", 2, "--view"},
      {"--axes RAX", 2, "--axes: orientation code 'RAX'"},
      {"--camera view=front", 2, "'front' is not a view"},
      {"--colour value --colour-volume " + path("missing.nrrd"), 1, path("missing.nrrd") + ": no such file"},
      {"--colour labels --label-table " + path("missing.txt"), 1, path("missing.txt") + ": no such file"},
      {"--colour labels --label-table " + table, 1, table + ": line 1: colour component '300'"},
      {"--label-table " + table, 2, "--label-table apply to --colour value or labels"}};
  for (const Bad& b : bad) {
    SCOPED_TRACE(b.args);
    r = run("render synthetic:sphere,n=16 --size 32x32 " + b.args + " -o " + path("out.png"));
    EXPECT_EQ(r.code, b.code) << r.output;
    EXPECT_NE(r.output.find(b.says), std::string::npos) << r.output;
    EXPECT_FALSE(fs::exists(path("out.png")));
  }
  EXPECT_EQ(fileCount(), 1u);
}
