// The point readers and `synthetic-points:`: known points written here in every encoding come back
// exactly; the shared files give the counts of MANIFEST.md and the bounds of an independent scan;
// synthetic points lie on their analytic surface with the documented frame; hostile files are
// refused promptly with the file and the reason.
#include <gtest/gtest.h>

#include <fcntl.h>
#include <sys/resource.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <future>
#include <map>
#include <random>
#include <sstream>

#include "core/shapes.h"
#include "fixtures.h"
#include "test_support.h"
#include "volumes/load.h"
#include "volumes/points.h"

using namespace isopoint;
using namespace isopoint::test;

namespace {

// --- writing known points ------------------------------------------------------------------------

/// One vertex of the mixed-type fixture, as the test means it (double precision).
struct Known {
  double x, y, z;       // x double, y short, z float
  double nx, ny, nz;    // nx float, ny int16, nz double (not unit: the reader normalises)
  double confidence;    // float32, declared before intensity
  double intensity;     // ushort: the value the reader must pick (intensity comes before confidence)
  int red;              // uchar, skipped
  std::vector<int> extra;  // list uint8 int32, skipped
};

const std::vector<Known> kKnown = {
    {-1234.5625, -321, 0.15625, 3, 0, 4, 0.5, 65535, 200, {7, -8}},
    {98765.25, 32767, -0.001, 0, -2, 0, -0.25, 0, 0, {}},
    {16777216.0, -32768, 3.0e38, -1, -1, -1, 1e-3, 1234, 255, {2147483647}},
    {0.0, 0, -7.5, 0.5, 7, -0.125, 0, 42, 1, {0, 0, 0}},
};

/// Appends `v` as the PLY type `type` in the given byte order.
void put(std::string& out, const std::string& type, double v, bool big) {
  auto bytes = [&](auto x) {
    char b[sizeof x];
    std::memcpy(b, &x, sizeof x);
    if (big) std::reverse(b, b + sizeof x);
    out.append(b, sizeof x);
  };
  if (type == "char" || type == "int8") bytes(std::int8_t(v));
  else if (type == "uchar" || type == "uint8") bytes(std::uint8_t(v));
  else if (type == "short" || type == "int16") bytes(std::int16_t(v));
  else if (type == "ushort" || type == "uint16") bytes(std::uint16_t(v));
  else if (type == "int" || type == "int32") bytes(std::int32_t(v));
  else if (type == "uint" || type == "uint32") bytes(std::uint32_t(v));
  else if (type == "float" || type == "float32") bytes(float(v));
  else if (type == "double" || type == "float64") bytes(double(v));
  else ADD_FAILURE() << "no such type in the test writer: " << type;
}

std::string text(double v) {
  char b[64];
  std::snprintf(b, sizeof b, "%.17g", v);
  return b;
}

/// The mixed-type fixture: two elements before the vertex element (one with a list), the
/// vertices, and faces after them; `encoding` is ascii, binary_little_endian or binary_big_endian.
std::string mixedPly(const std::string& encoding) {
  std::string h = "ply\nformat " + encoding + " 1.0\ncomment written by points_test\nobj_info mixed types\n";
  h += "element material 2\nproperty uchar id\nproperty list uchar int refs\nproperty double weight\n";
  h += "element camera 1\nproperty float32 fov\n";
  h += "element vertex " + std::to_string(kKnown.size()) + "\n";
  h += "property double x\nproperty float32 confidence\nproperty short y\nproperty float z\nproperty uchar red\n";
  h += "property float nx\nproperty int16 ny\nproperty double nz\nproperty ushort intensity\n";
  h += "property list uint8 int32 extra\n";
  h += "element face 2\nproperty list uchar int vertex_indices\nend_header\n";
  const bool ascii = encoding == "ascii", big = encoding == "binary_big_endian";
  std::string body;
  auto record = [&](const std::vector<std::pair<std::string, double>>& fields) {
    std::string line;
    for (const auto& [type, v] : fields) {
      if (ascii) line += (line.empty() ? "" : " ") + text(v);
      else put(body, type, v, big);
    }
    if (ascii) body += line + "\n";
  };
  auto withList = [](std::vector<std::pair<std::string, double>> fields, const std::string& countType,
                     const std::string& itemType, const std::vector<int>& items) {
    fields.push_back({countType, double(items.size())});
    for (int item : items) fields.push_back({itemType, double(item)});
    return fields;
  };
  for (const auto& [id, refs, weight] : std::vector<std::tuple<int, std::vector<int>, double>>{{1, {10, 20, 30}, 0.5}, {2, {}, -1.5}}) {
    auto fields = withList({{"uchar", double(id)}}, "uchar", "int", refs);
    fields.push_back({"double", weight});
    record(fields);
  }
  record({{"float32", 60.0}});
  for (const Known& k : kKnown) {
    auto fields = std::vector<std::pair<std::string, double>>{
        {"double", k.x},  {"float32", k.confidence}, {"short", k.y},   {"float", k.z},         {"uchar", double(k.red)},
        {"float", k.nx}, {"int16", k.ny},           {"double", k.nz}, {"ushort", k.intensity}};
    record(withList(fields, "uint8", "int32", k.extra));
  }
  record(withList({}, "uchar", "int", {0, 1, 2}));
  record(withList({}, "uchar", "int", {2, 1, 0}));
  return h + body;
}

glm::vec3 expectedNormal(const Known& k) { return glm::vec3(glm::normalize(glm::dvec3(k.nx, k.ny, k.nz))); }

void expectKnownPoints(const PointCloud& c) {
  ASSERT_EQ(c.size(), kKnown.size());
  ASSERT_EQ(c.normals.size(), kKnown.size());
  ASSERT_EQ(c.values.size(), kKnown.size());
  EXPECT_EQ(c.valueName, "intensity");
  for (std::size_t i = 0; i < kKnown.size(); ++i) {
    const Known& k = kKnown[i];
    EXPECT_EQ(c.positions[i], glm::vec3(float(k.x), float(k.y), float(k.z))) << "vertex " << i;
    const glm::vec3 n = expectedNormal(k);
    for (int a = 0; a < 3; ++a) EXPECT_NEAR(c.normals[i][a], n[a], 1e-6) << "vertex " << i << " axis " << a;
    EXPECT_EQ(c.values[i], float(k.intensity)) << "vertex " << i;
  }
}

template <class T>
bool contains(const std::vector<T>& v, const T& x) {
  return std::find(v.begin(), v.end(), x) != v.end();
}

bool anyNoteHas(const PointFileInfo& info, const std::string& text) {
  for (const std::string& note : info.notes)
    if (note.find(text) != std::string::npos) return true;
  return false;
}

/// Fails unless `read` throws a VolumeError whose message names `input` and says `reason`.
template <class Read>
void expectRefusal(const Read& read, const std::string& input, const std::string& reason) {
  try {
    read();
    ADD_FAILURE() << input << ": no error, expected one saying '" << reason << "'";
  } catch (const VolumeError& e) {
    const std::string message = e.what();
    EXPECT_EQ(message.rfind(input, 0), 0u) << "does not start with the input's name: " << message;
    EXPECT_NE(message.find(reason), std::string::npos) << "should say '" << reason << "': " << message;
  } catch (const std::exception& e) {
    ADD_FAILURE() << input << ": not a VolumeError: " << e.what();
  }
}

void expectFileRefused(const std::string& path, const std::string& reason, const PointLoadOptions& options = {}) {
  expectRefusal([&] { (void)loadPoints(path, options); }, path, reason);
}

void expectBytesRefused(const std::string& format, const std::string& bytes, const std::string& reason,
                        const PointLoadOptions& options = {}) {
  const std::string name = "mem." + format;
  expectRefusal([&] { (void)parsePoints(format, reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size(), name, options); },
                name, reason);
}

PointCloud parseText(const std::string& format, const std::string& bytes, PointFileInfo* info = nullptr) {
  return parsePoints(format, reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size(), "mem." + format, {}, info);
}

std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

long peakRssKiB() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return usage.ru_maxrss;
}

}  // namespace

// --- PLY -----------------------------------------------------------------------------------------

TEST(PlyReader, MixedTypesAndElementsBeforeTheVerticesInEveryEncoding) {
  TempFolder dir("points_ply");
  for (const std::string encoding : {"ascii", "binary_little_endian", "binary_big_endian"}) {
    SCOPED_TRACE(encoding);
    PointFileInfo info;
    const std::string path = dir.file(encoding + ".ply", mixedPly(encoding));
    const PointCloud c = loadPoints(path, {}, &info);
    expectKnownPoints(c);
    EXPECT_EQ(info.format, encoding == "ascii" ? "PLY ASCII"
                           : encoding == "binary_little_endian" ? "PLY binary little-endian"
                                                                : "PLY binary big-endian");
    EXPECT_EQ(info.count, kKnown.size());
    EXPECT_TRUE(info.normals);
    const std::vector<std::string> declared = {"x float64",  "confidence float32", "y int16",  "z float32",
                                               "red uint8",  "nx float32",         "ny int16", "nz float64",
                                               "intensity uint16", "extra list uint8 int32"};
    EXPECT_EQ(info.properties, declared);
    EXPECT_TRUE(anyNoteHas(info, "3 other elements skipped (material 2, camera 1, face 2)"));
    // The header alone says the same.
    const PointFileInfo head = inspectPoints(path, {});
    EXPECT_EQ(head.count, kKnown.size());
    EXPECT_EQ(head.properties, declared);
  }
}

TEST(PlyReader, FoundByMagicWithoutAnExtensionAndByUpperCaseExtension) {
  TempFolder dir("points_magic");
  const std::string bare = dir.file("cloud", mixedPly("binary_little_endian"));
  const std::string upper = dir.file("CLOUD.PLY", mixedPly("ascii"));
  EXPECT_TRUE(isPointInput(bare));
  EXPECT_TRUE(isPointInput(upper));
  expectKnownPoints(loadPoints(bare, {}));
  expectKnownPoints(loadPoints(upper, {}));
  const std::string crlf = dir.file("crlf", "ply\r\nformat ascii 1.0\r\nelement vertex 1\r\nproperty float x\r\n"
                                            "property float y\r\nproperty float z\r\nend_header\r\n1 2 3\r\n");
  EXPECT_TRUE(isPointInput(crlf));
  EXPECT_EQ(loadPoints(crlf, {}).positions.at(0), glm::vec3(1, 2, 3));
  const std::string off = dir.file("mesh", "NOFF\n1 0 0\n1 2 3 0 0 1\n");
  EXPECT_TRUE(isPointInput(off));
  EXPECT_FALSE(isPointInput(dir.file("notes", "plywood\n")));
  EXPECT_FALSE(isPointInput(dir.path("missing")));
  EXPECT_FALSE(isPointInput("synthetic:sphere"));
  EXPECT_TRUE(isPointInput("synthetic-points:sphere"));
  EXPECT_TRUE(isPointInput(dir.path("not-yet-there.xyz")));  // by name: loading says it is missing
}

TEST(PlyReader, ZeroNormalDropsAllNormalsWithANoteNamingTheVertex) {
  const std::string ply = "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
                          "property float nx\nproperty float ny\nproperty float nz\nproperty uchar quality\n"
                          "property float scalar\nend_header\n"
                          "1 2 3 0 0 5 7 0.5\n4 5 6 0 0 0 8 0.25\n7 8 9 1 0 0 9 0.125\n";
  PointFileInfo info;
  const PointCloud c = parseText("ply", ply, &info);
  ASSERT_EQ(c.size(), 3u);
  EXPECT_FALSE(c.hasNormals());
  EXPECT_FALSE(info.normals);
  EXPECT_TRUE(anyNoteHas(info, "normals dropped: vertex 1 has a zero normal")) << ::testing::PrintToString(info.notes);
  EXPECT_EQ(c.valueName, "quality");  // quality comes before scalar
  EXPECT_EQ(c.values, (std::vector<float>{7, 8, 9}));
  EXPECT_EQ(c.positions[2], glm::vec3(7, 8, 9));
}

// --- XYZ, PWN, OFF -------------------------------------------------------------------------------

TEST(TextPointReaders, XyzPwnOffNoffCoffGiveTheKnownPoints) {
  const std::vector<glm::vec3> known = {{1.5f, -2.25f, 1000.0f}, {-0.0005f, 7.0f, 123456.75f}, {3, 4, -5}};
  PointFileInfo info;
  const PointCloud xyz = parseText("xyz", "# comment\n1.5 -2.25 1e3\n\n   -0.5e-3 +7 123456.75  \n\t# indented\r\n3 4 -5\r\n", &info);
  EXPECT_EQ(xyz.positions, known);
  EXPECT_FALSE(xyz.hasNormals());
  EXPECT_EQ(info.format, "XYZ");
  EXPECT_EQ(info.count, 3u);

  const PointCloud pwn = parseText("pwn", "1.5 -2.25 1e3 0 0 2\n-0.5e-3 7 123456.75 -3 0 0\n3 4 -5 1 1 0", &info);
  EXPECT_EQ(pwn.positions, known);
  ASSERT_EQ(pwn.normals.size(), 3u);
  EXPECT_EQ(pwn.normals[0], glm::vec3(0, 0, 1));
  EXPECT_EQ(pwn.normals[1], glm::vec3(-1, 0, 0));
  EXPECT_NEAR(pwn.normals[2].x, std::sqrt(0.5), 1e-7);
  EXPECT_EQ(info.format, "PWN");
  EXPECT_TRUE(info.normals);

  const std::string vertices = "1.5 -2.25 1e3\n-0.5e-3 7 123456.75\n3 4 -5\n";
  const std::string faces = "3 0 1 2\n3 2 1 0\n";
  const PointCloud off = parseText("off", "OFF\n# a comment\n\n3 2 0\n" + vertices + faces, &info);
  EXPECT_EQ(off.positions, known);
  EXPECT_EQ(info.format, "OFF");
  EXPECT_TRUE(anyNoteHas(info, "2 faces skipped"));

  const PointCloud sameLine = parseText("off", "OFF 3 2 0\n" + vertices + faces);
  EXPECT_EQ(sameLine.positions, known);

  const PointCloud noff = parseText("off", "NOFF\n3 0 0\n1.5 -2.25 1e3 0 0 -9\n-0.5e-3 7 123456.75 0 4 0 # tail\n3 4 -5 1 0 0\n", &info);
  EXPECT_EQ(noff.positions, known);
  ASSERT_EQ(noff.normals.size(), 3u);
  EXPECT_EQ(noff.normals[0], glm::vec3(0, 0, -1));
  EXPECT_EQ(noff.normals[1], glm::vec3(0, 1, 0));
  EXPECT_TRUE(info.normals);

  const PointCloud coff = parseText("off", "COFF\n3 1 0\n1.5 -2.25 1e3 255 0 0 255\n-0.5e-3 7 123456.75 0 255 0\n3 4 -5 0.5 0.5 0.5 1\n3 0 1 2\n");
  EXPECT_EQ(coff.positions, known);
  EXPECT_FALSE(coff.hasNormals());

  const PointCloud cnoff = parseText("off", "CNOFF\n1 0 0\n1 2 3 0 2 0 9 9 9\n");
  EXPECT_EQ(cnoff.positions.at(0), glm::vec3(1, 2, 3));
  EXPECT_EQ(cnoff.normals.at(0), glm::vec3(0, 1, 0));
}

TEST(TextPointReaders, FilesThroughLoadAndInspect) {
  TempFolder dir("points_text");
  const std::string xyz = dir.file("a.xyz", "# x y z\n1 2 3\n4 5 6\n\n7 8 9\n");
  PointFileInfo info = inspectPoints(xyz, {});
  EXPECT_EQ(info.format, "XYZ");
  EXPECT_EQ(info.count, 3u);
  EXPECT_FALSE(info.normals);
  EXPECT_EQ(loadPoints(xyz, {}).positions.at(2), glm::vec3(7, 8, 9));
  const std::string pwn = dir.file("b.pwn", "1 2 3 0 0 1\n");
  info = inspectPoints(pwn, {});
  EXPECT_EQ(info.format, "PWN");
  EXPECT_TRUE(info.normals);
  const std::string off = dir.file("c.OFF", "OFF\n2 0 0\n1 2 3\n4 5 6\n");
  info = inspectPoints(off, {});
  EXPECT_EQ(info.count, 2u);
  EXPECT_EQ(loadPoints(off, {}).positions.at(1), glm::vec3(4, 5, 6));
  // Inspecting reads 64 KiB for the columns: past them it counts the points but says it cannot tell.
  std::string comments;
  while (comments.size() < 70000) comments += "# a long preamble of comments\n";
  const std::string late = dir.file("late.pwn", comments + "1 2 3 0 0 1\n4 5 6 0 1 0\n");
  info = inspectPoints(late, {});
  EXPECT_EQ(info.count, 2u);
  EXPECT_TRUE(anyNoteHas(info, "whether the points have normals is known only once they are read"));
  EXPECT_EQ(loadPoints(late, {}, &info).normals.at(1), glm::vec3(0, 1, 0));
  EXPECT_TRUE(info.normals);
}

// --- the shared files ----------------------------------------------------------------------------

namespace {

/// Bounds of the first `count` data lines after `end_header` (or of every line of an XYZ file),
/// read with iostreams: an independent scan of the text, not the reader.
Bounds scanBounds(const std::string& path, std::uint64_t count, bool afterHeader, std::uint64_t* lines = nullptr) {
  std::ifstream in(path);
  std::string line;
  if (afterHeader)
    while (std::getline(in, line) && line.rfind("end_header", 0) != 0) {
    }
  Bounds b;
  std::uint64_t n = 0;
  while (n < count && std::getline(in, line)) {
    std::istringstream words(line);
    float x, y, z;
    if (!(words >> x >> y >> z)) continue;
    b.add(glm::dvec3(x, y, z));
    ++n;
  }
  if (lines) *lines = n;
  return b;
}

void expectBounds(const Bounds& got, const Bounds& want) {
  for (int a = 0; a < 3; ++a) {
    EXPECT_NEAR(got.lo[a], want.lo[a], 1e-6 * std::max(1.0, std::abs(want.lo[a]))) << "axis " << a;
    EXPECT_NEAR(got.hi[a], want.hi[a], 1e-6 * std::max(1.0, std::abs(want.hi[a]))) << "axis " << a;
  }
}

}  // namespace

TEST(SharedPointFiles, BunniesHaveTheManifestCountsAndTheScannedBounds) {
  const std::string data = dataDir();
  if (data.empty()) GTEST_SKIP() << "../shared/data is absent";
  // MANIFEST.md section 3.
  const std::map<std::string, std::uint64_t> counts = {{"bun_zipper.ply", 35947},     {"bun_zipper_res2.ply", 8171},
                                                       {"bun_zipper_res3.ply", 1889}, {"bun_zipper_res4.ply", 453},
                                                       {"bun000.ply", 40256},         {"bun045.ply", 40097}};
  for (const auto& [file, count] : counts) {
    SCOPED_TRACE(file);
    const std::string path = data + "/points/bunny/" + file;
    PointFileInfo info;
    const PointCloud c = loadPoints(path, {}, &info);
    EXPECT_EQ(c.size(), count);
    EXPECT_EQ(info.count, count);
    EXPECT_EQ(info.format, "PLY ASCII");
    EXPECT_FALSE(c.hasNormals());
    expectBounds(c.bounds(), scanBounds(path, count, true));
    const bool zipper = file.rfind("bun_zipper", 0) == 0;
    if (zipper) {
      EXPECT_EQ(c.valueName, "intensity");
      EXPECT_EQ(c.values.size(), count);
      EXPECT_EQ(info.properties, (std::vector<std::string>{"x float32", "y float32", "z float32", "confidence float32", "intensity float32"}));
    } else {
      EXPECT_FALSE(c.hasValues());
      EXPECT_TRUE(anyNoteHas(info, "range_grid 204800")) << ::testing::PrintToString(info.notes);
    }
    EXPECT_EQ(inspectPoints(path, {}).count, count);
  }
}

TEST(SharedPointFiles, ZipperIntensityIsTheFifthColumn) {
  const std::string data = dataDir();
  if (data.empty()) GTEST_SKIP() << "../shared/data is absent";
  const std::string path = data + "/points/bunny/bun_zipper.ply";
  std::ifstream in(path);
  std::string line;
  while (std::getline(in, line) && line != "end_header") {
  }
  std::vector<float> intensity;
  for (int i = 0; i < 100 && std::getline(in, line); ++i) {
    std::istringstream words(line);
    float x, y, z, confidence, value;
    words >> x >> y >> z >> confidence >> value;
    intensity.push_back(value);
  }
  const PointCloud c = loadPoints(path, {});
  ASSERT_GE(c.values.size(), intensity.size());
  for (std::size_t i = 0; i < intensity.size(); ++i) EXPECT_FLOAT_EQ(c.values[i], intensity[i]) << "vertex " << i;
}

TEST(SharedPointFiles, KittenAndOniCarryUnitNormals) {
  const std::string data = dataDir();
  if (data.empty()) GTEST_SKIP() << "../shared/data is absent";
  for (const auto& [file, count] : std::vector<std::pair<std::string, std::uint64_t>>{{"kitten.xyz", 5210}, {"oni.pwn", 1435}}) {
    SCOPED_TRACE(file);
    const std::string path = data + "/points/cgal/" + file;
    PointFileInfo info;
    const PointCloud c = loadPoints(path, {}, &info);
    EXPECT_EQ(c.size(), count);
    ASSERT_EQ(c.normals.size(), count);
    for (const glm::vec3& n : c.normals) ASSERT_NEAR(glm::length(glm::dvec3(n)), 1.0, 1e-6);
    std::uint64_t scanned = 0;
    expectBounds(c.bounds(), scanBounds(path, count + 1, false, &scanned));
    EXPECT_EQ(scanned, count);
    // The file's normals are unit already: the reader's must equal them.
    std::istringstream first(slurp(path));
    double x, y, z, nx, ny, nz;
    first >> x >> y >> z >> nx >> ny >> nz;
    EXPECT_NEAR(c.normals[0].x, nx, 1e-5);
    EXPECT_NEAR(c.normals[0].y, ny, 1e-5);
    EXPECT_NEAR(c.normals[0].z, nz, 1e-5);
    EXPECT_EQ(inspectPoints(path, {}).count, count);
  }
}

// --- synthetic-points ----------------------------------------------------------------------------

TEST(SyntheticPoints, SphereLiesOnItsSurfaceInTheVolumeFrame) {
  const PointCloud c = makeSyntheticPoints("synthetic-points:sphere,count=5000");
  ASSERT_EQ(c.size(), 5000u);
  ASSERT_TRUE(c.truth);
  ASSERT_EQ(c.normals.size(), 5000u);
  const glm::dvec3 centre(31.5);  // (n - 1) / 2 with the default n = 64
  const double radius = 64 / 3.0;
  glm::dvec3 mean(0.0);
  int upper = 0;
  for (std::size_t i = 0; i < c.size(); ++i) {
    const glm::dvec3 p(c.positions[i]);
    ASSERT_NEAR(glm::length(p - centre), radius, 1e-5) << "point " << i;
    ASSERT_LE(c.truth->distance(p), 1e-5) << "point " << i;
    const glm::dvec3 n = c.truth->normal(p);
    for (int a = 0; a < 3; ++a) ASSERT_NEAR(c.normals[i][a], n[a], 1e-5) << "point " << i;
    mean += p;
    upper += p.z > centre.z;
  }
  mean /= double(c.size());
  // Uniform on the sphere: the mean is the centre (each coordinate has sd R / sqrt(3 N) ~ 0.17).
  for (int a = 0; a < 3; ++a) EXPECT_NEAR(mean[a], centre[a], 1.0);
  EXPECT_NEAR(upper / 5000.0, 0.5, 0.035);
}

TEST(SyntheticPoints, TorusIsUniformByArea) {
  const PointCloud c = makeSyntheticPoints("synthetic-points:torus,count=20000,seed=7");
  const glm::dvec3 centre(31.5);
  const double R = 16, r = 6.4;  // n/4 and n/10
  int outer = 0;
  for (std::size_t i = 0; i < c.size(); ++i) {
    const glm::dvec3 d = glm::dvec3(c.positions[i]) - centre;
    const double q = std::hypot(d.x, d.y) - R;
    ASSERT_NEAR(std::hypot(q, d.z), r, 1e-5) << "point " << i;
    ASSERT_LE(c.truth->distance(glm::dvec3(c.positions[i])), 1e-5);
    const glm::dvec3 n = c.truth->normal(glm::dvec3(c.positions[i]));
    for (int a = 0; a < 3; ++a) ASSERT_NEAR(c.normals[i][a], n[a], 1e-4) << "point " << i;
    outer += q > 0;
  }
  // The outer half of the tube holds (pi R + 2 r) / (2 pi R) of the area (0.627), not half.
  const double expected = (M_PI * R + 2 * r) / (2 * M_PI * R);
  EXPECT_NEAR(outer / 20000.0, expected, 0.015);
}

TEST(SyntheticPoints, CubeFacesGetASixthEachWithFaceNormals) {
  const PointCloud c = makeSyntheticPoints("synthetic-points:cube,count=12000,a=10,sx=2");
  const double a = 10;
  const glm::dvec3 centre(63, 31.5, 31.5);  // sx = 2 doubles the frame along x
  std::map<std::pair<int, int>, int> faces;
  for (std::size_t i = 0; i < c.size(); ++i) {
    const glm::dvec3 d = glm::dvec3(c.positions[i]) - centre;
    int axis = 0;
    for (int k = 1; k < 3; ++k)
      if (std::abs(d[k]) > std::abs(d[axis])) axis = k;
    ASSERT_NEAR(std::abs(d[axis]), a, 1e-5) << "point " << i;
    for (int k = 0; k < 3; ++k) ASSERT_LE(std::abs(d[k]), a + 1e-5);
    glm::vec3 n(0.0f);
    n[axis] = d[axis] > 0 ? 1.0f : -1.0f;
    ASSERT_EQ(c.normals[i], n) << "point " << i;
    ASSERT_LE(c.truth->distance(glm::dvec3(c.positions[i])), 1e-5);
    ++faces[{axis, d[axis] > 0}];
  }
  ASSERT_EQ(faces.size(), 6u);
  for (const auto& [face, count] : faces) EXPECT_NEAR(count, 2000, 5 * std::sqrt(2000 * 5.0 / 6)) << face.first << face.second;
}

TEST(SyntheticPoints, SigmaIsTheStandardDeviationOfTheSignedDistance) {
  const PointCloud c = makeSyntheticPoints("synthetic-points:sphere,count=20000,sigma=0.5,seed=3");
  const PointCloud clean = makeSyntheticPoints("synthetic-points:sphere,count=20000,sigma=0,seed=3");
  double sum = 0, sum2 = 0;
  for (std::size_t i = 0; i < c.size(); ++i) {
    const double sd = glm::length(glm::dvec3(c.positions[i]) - glm::dvec3(31.5)) - 64 / 3.0;
    sum += sd;
    sum2 += sd * sd;
    // Normals are those of the unmoved point, which lies along the same ray.
    ASSERT_NEAR(glm::dot(glm::dvec3(c.normals[i]), glm::dvec3(clean.normals[i])), 1.0, 1e-6);
  }
  const double mean = sum / c.size(), sd = std::sqrt(sum2 / c.size() - mean * mean);
  EXPECT_NEAR(sd, 0.5, 0.025);
  EXPECT_NEAR(mean, 0.0, 0.02);
}

TEST(SyntheticPoints, SeedsReproduceAndDiffer) {
  const PointCloud a = makeSyntheticPoints("synthetic-points:torus,count=1000,seed=5,sigma=0.1");
  const PointCloud b = makeSyntheticPoints("synthetic-points:torus,count=1000,seed=5,sigma=0.1");
  const PointCloud c = makeSyntheticPoints("synthetic-points:torus,count=1000,seed=6,sigma=0.1");
  EXPECT_EQ(a.positions, b.positions);
  EXPECT_EQ(a.normals, b.normals);
  std::size_t same = 0;
  for (std::size_t i = 0; i < a.size(); ++i) same += a.positions[i] == c.positions[i];
  EXPECT_EQ(same, 0u);
  const PointCloud bare = makeSyntheticPoints("synthetic-points:sphere,count=10,normals=none");
  EXPECT_EQ(bare.size(), 10u);
  EXPECT_FALSE(bare.hasNormals());
  EXPECT_EQ(makeSyntheticPoints("synthetic-points:sphere").size(), 10000u);
}

TEST(SyntheticPoints, SameSurfaceAsTheVolumeSpec) {
  // The volume spec's truth and the point spec's must be one surface, sizes and spacing included.
  for (const std::string keys : {"sphere,n=32,radius=9,sy=0.5", "torus,n=40,R=12,r=3", "cube,n=20,sz=3"}) {
    SCOPED_TRACE(keys);
    const Grid g = makeSynthetic("synthetic:" + keys);
    const PointCloud c = makeSyntheticPoints("synthetic-points:" + keys + ",count=500");
    for (const glm::vec3& p : c.positions) ASSERT_LE(g.truth->distance(glm::dvec3(p)), 1e-5);
    std::mt19937 rng(1);
    std::uniform_real_distribution<double> u(-5, 50);
    for (int i = 0; i < 100; ++i) {
      const glm::dvec3 q(u(rng), u(rng), u(rng));
      EXPECT_NEAR(c.truth->signedField(q), g.truth->signedField(q), 1e-12);
    }
  }
}

TEST(SyntheticPoints, BadSpecsNameTheSpecAndTheKey) {
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"synthetic-points:sphere,noise=0.1", "unknown key 'noise'"},
      {"synthetic-points:sphere,R=3", "unknown key 'R'"},
      {"synthetic-points:ml", "no uniform surface sampler"},
      {"synthetic-points:phantom", "no uniform surface sampler"},
      {"synthetic-points:pyramid", "unknown synthetic-points shape 'pyramid'"},
      {"synthetic-points:", "missing shape name"},
      {"synthetic-points:sphere,count=0", "count must be"},
      {"synthetic-points:sphere,count=50000001", "count must be"},
      {"synthetic-points:sphere,count=2.5", "count must be"},
      {"synthetic-points:sphere,count=lots", "value of 'count' is not a number"},
      {"synthetic-points:sphere,sigma=-1", "sigma must not be negative"},
      {"synthetic-points:sphere,normals=maybe", "normals must be exact or none"},
      {"synthetic-points:sphere,n=3", "n must be a whole number"},
      {"synthetic-points:sphere,seed=-1", "seed must be"},
      {"synthetic-points:sphere,radius=-2", "radius must be positive"},
      {"synthetic-points:sphere,sx=0", "spacing must be positive"},
      {"synthetic-points:torus,R=2,r=3", "r must not exceed R"},
      {"synthetic-points:sphere,seed=1,seed=2", "given twice"},
      {"synthetic-points:sphere,radius=1e300,count=10", "beyond the float range"},
  };
  for (const auto& bad : cases) {
    const std::string& spec = bad.first;
    const std::string& reason = bad.second;
    expectRefusal([&] { (void)makeSyntheticPoints(spec); }, spec, reason);
    expectRefusal([&] { (void)loadPoints(spec, {}); }, spec, reason);
  }
  // Inspecting checks the spec without sampling.
  expectRefusal([&] { (void)inspectPoints("synthetic-points:cube,r=1", {}); }, "synthetic-points:cube,r=1", "unknown key 'r'");
  const PointFileInfo info = inspectPoints("synthetic-points:torus,count=50000000,normals=none", {});
  EXPECT_EQ(info.count, 50000000u);
  EXPECT_FALSE(info.normals);
  EXPECT_EQ(info.format, "synthetic-points");
}

TEST(SyntheticPoints, BudgetIsCheckedBeforeSampling) {
  PointLoadOptions small;
  small.maxMemory = 1 << 20;
  const std::string spec = "synthetic-points:sphere,count=50000000";
  const auto start = std::chrono::steady_clock::now();
  expectRefusal([&] { (void)loadPoints(spec, small); }, spec, "more than the memory budget of 1.0 MiB");
  EXPECT_LT(std::chrono::steady_clock::now() - start, std::chrono::seconds(1));
}

// --- hostile input -------------------------------------------------------------------------------

namespace {

const std::string kXyzHeader = "ply\nformat binary_little_endian 1.0\nelement vertex ";
const std::string kXyzProps = "\nproperty float x\nproperty float y\nproperty float z\nend_header\n";

std::string floats(std::initializer_list<float> v) {
  std::string s;
  for (float f : v) put(s, "float", f, false);
  return s;
}

}  // namespace

TEST(HostilePoints, LyingPlyHeadersAreRefusedWithTheReason) {
  TempFolder dir("points_hostile_ply");
  const std::string good = kXyzHeader + "2" + kXyzProps + floats({1, 2, 3, 4, 5, 6});
  const std::string ascii = "ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nproperty float y\nproperty float z\nend_header\n";
  std::string comments;
  while (comments.size() < 70000) comments += "comment padding padding\n";
  // The cases from "nan.ply" on have a sound header: only reading the points finds what is wrong.
  const std::vector<std::tuple<std::string, std::string, std::string>> cases = {
      {"empty.ply", "", "not a PLY file"},
      {"random.ply", std::string("\x93\x11\xfe\x00garbage\n", 12) + std::string(200, '\x7f'), "not a PLY file"},
      {"truncated.ply", good.substr(0, good.size() - 5), "truncated"},
      {"lying.ply", kXyzHeader + "1099511627776" + kXyzProps + floats({1, 2, 3}), "lying count"},
      {"lying_ascii.ply", "ply\nformat ascii 1.0\nelement vertex 1099511627776\nproperty float x\nproperty float y\nproperty float z\nend_header\n1 2 3\n", "lying count"},
      {"overflow.ply", "ply\nformat binary_big_endian 1.0\nelement vertex 18446744073709551615\nproperty double x\nproperty double y\nproperty double z\nend_header\n", "2^64"},
      {"overflow_product.ply", "ply\nformat binary_little_endian 1.0\nelement a 9223372036854775808\nproperty uchar i\nproperty uchar j\nelement vertex 9223372036854775807\nproperty uchar x\nproperty uchar y\nproperty uchar z\nend_header\n", "2^64"},
      {"huge.ply", kXyzHeader + "99999999999999999999" + kXyzProps, "not a whole number below 2^64"},
      {"negative.ply", kXyzHeader + "-5" + kXyzProps, "not a whole number"},
      {"type.ply", "ply\nformat ascii 1.0\nelement vertex 1\nproperty float16 x\nproperty float y\nproperty float z\nend_header\n1 2 3\n", "unknown PLY property type 'float16'"},
      {"listtype.ply", "ply\nformat ascii 1.0\nelement face 1\nproperty list float int v\nelement vertex 1\nproperty float x\nproperty float y\nproperty float z\nend_header\n1 0\n1 2 3\n", "integer type"},
      {"noy.ply", "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float z\nend_header\n1 2\n", "no 'y' property"},
      {"listx.ply", "ply\nformat ascii 1.0\nelement vertex 1\nproperty list uchar float x\nproperty float y\nproperty float z\nend_header\n1 1 2 3\n", "is a list"},
      {"noend.ply", "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nproperty float z\n1 2 3\n", "unknown PLY header line"},
      {"noend2.ply", "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nproperty float z\n", "no end_header"},
      {"long.ply", "ply\nformat ascii 1.0\n" + comments + "element vertex 1\nproperty float x\nproperty float y\nproperty float z\nend_header\n1 2 3\n", "longer than 65536 bytes"},
      {"format.ply", "ply\nformat binary_middle_endian 1.0\nelement vertex 1\nproperty float x\nproperty float y\nproperty float z\nend_header\n", "unknown PLY format"},
      {"version.ply", "ply\nformat ascii 2.0\nelement vertex 1\nproperty float x\nproperty float y\nproperty float z\nend_header\n1 2 3\n", "unsupported PLY version"},
      {"noformat.ply", "ply\nelement vertex 1\nproperty float x\nproperty float y\nproperty float z\nend_header\n1 2 3\n", "no format line"},
      {"novertex.ply", "ply\nformat ascii 1.0\nelement face 1\nproperty list uchar int v\nend_header\n3 0 1 2\n", "no vertex element"},
      {"twice.ply", "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float x\nproperty float y\nproperty float z\nend_header\n", "twice"},
      {"orphan.ply", "ply\nformat ascii 1.0\nproperty float x\nelement vertex 1\nend_header\n", "property before any element"},
      {"nan.ply", ascii + "1 2 3\nnan 5 6\n", "vertex 1 has a non-finite coordinate"},
      {"inf.ply", kXyzHeader + "1" + kXyzProps + floats({1, INFINITY, 3}), "vertex 0 has a non-finite coordinate"},
      {"big.ply", ascii + "1 2 3\n1e39 5 6\n", "vertex 1 has a non-finite coordinate"},
      {"word.ply", ascii + "1 2 3\n4 five 6\n", "'five' is not a number"},
      {"short.ply", ascii + "1 2 3\n4 5      \n", "vertex 1 (line 9) has fewer values"},
      {"long_row.ply", ascii + "1 2 3 4\n4 5 6\n", "vertex 0 (line 8) has more values"},
      {"ascii_truncated.ply", ascii + "1 2 3\n\n\n\n\n\n", "truncated"},
      {"list_past_end.ply", "ply\nformat binary_little_endian 1.0\nelement face 1\nproperty list uchar int v\n" + std::string("element vertex 1") + kXyzProps + std::string("\xff", 1) + floats({1, 2, 3}), "truncated"},
      {"list_negative.ply", "ply\nformat binary_little_endian 1.0\nelement face 1\nproperty list char int v\n" + std::string("element vertex 1") + kXyzProps + std::string("\xff", 1) + floats({1, 2, 3}), "negative length"},
      {"list_short.ply", "ply\nformat ascii 1.0\nelement face 1\nproperty list uchar int v\nelement vertex 1\nproperty float x\nproperty float y\nproperty float z\nend_header\n200 1 2\n1 2 3\n", "fewer items"},
      {"empty_element.ply", "ply\nformat ascii 1.0\nelement nothing 1000000\nelement vertex 1\nproperty float x\nproperty float y\nproperty float z\nend_header\n1 2 3\n", "has no properties"},
      {"no_points.ply", kXyzHeader + "0" + kXyzProps, "holds no points"},
  };
  bool soundHeader = false;
  for (const auto& [file, bytes, reason] : cases) {
    SCOPED_TRACE(file);
    const std::string path = dir.file(file, bytes);
    expectFileRefused(path, reason);
    expectBytesRefused("ply", bytes, reason);
    soundHeader = soundHeader || file == "nan.ply";
    if (!soundHeader) expectRefusal([&] { (void)inspectPoints(path, {}); }, path, reason);  // the header alone is enough
  }
}

TEST(HostilePoints, ATerabyteCountInATinyFileAllocatesNothing) {
  TempFolder dir("points_hostile_rss");
  const std::string path = dir.file("lying.ply", kXyzHeader + "1099511627776" + kXyzProps + floats({1, 2, 3, 4, 5, 6}));
  PointLoadOptions unlimited;
  unlimited.maxMemory = std::uint64_t(1) << 62;  // so that only the bytes check stands in the way
  const long before = peakRssKiB();
  expectFileRefused(path, "lying count", unlimited);
  expectRefusal([&] { (void)inspectPoints(path, unlimited); }, path, "lying count");
  EXPECT_LT(peakRssKiB() - before, 64 * 1024) << "peak RSS grew by more than 64 MiB";
}

TEST(HostilePoints, BudgetNamesTheNeedTheBudgetAndTheFile) {
  TempFolder dir("points_budget");
  std::string body;
  for (int i = 0; i < 1000; ++i) body += floats({float(i), 0, 0});
  const std::string path = dir.file("thousand.ply", kXyzHeader + "1000" + kXyzProps + body);
  PointLoadOptions small;
  small.maxMemory = 20000;
  small.bytesPerPoint = 32;
  const double file = double(std::filesystem::file_size(path));
  char need[256];
  std::snprintf(need, sizeof need, "needs %.1f KiB (1000 points at 32 bytes each, plus the %.1f KiB file held while reading), "
                "more than the memory budget of 19.5 KiB (--max-memory)", (32000 + file) / 1024, file / 1024);
  expectFileRefused(path, need, small);
  small.maxMemory = 1 << 20;
  EXPECT_EQ(loadPoints(path, small).size(), 1000u);
  // The info says what loading would need.
  small.maxMemory = 20000;
  EXPECT_TRUE(anyNoteHas(inspectPoints(path, small), "more than the memory budget"));
}

TEST(HostilePoints, TextFormatsRefuseBadLinesAndLyingCounts) {
  TempFolder dir("points_hostile_text");
  std::string longOff = "OFF\n";
  while (longOff.size() < 70000) longOff += "# a comment that goes on\n";
  longOff += "1 0 0\n1 2 3\n";
  const std::vector<std::tuple<std::string, std::string, std::string>> cases = {
      {"columns.xyz", "1 2 3\n4 5 6\n7 8 9 10\n", "line 3 has 4 columns, the first point's line 1 has 3"},
      {"first.xyz", "# c\n1 2 3 4\n", "line 2 has 4 columns"},
      {"mixed.pwn", "1 2 3 0 0 1\n4 5 6\n", "line 2 has 3 columns, the first point's line 1 has 6"},
      {"word.xyz", "1 2 3\n4 5 x\n", "line 2: 'x' is not a number"},
      {"inf.xyz", "1 2 3\n4 5 inf\n", "line 2: point 1 has a non-finite coordinate"},
      {"empty.xyz", "# nothing\n\n", "holds no points"},
      {"binary.xyz", std::string("1 2 \x01\x00\xff\n", 8), "line 1: '\?\?\?' is not a number"},
      {"lying.off", "OFF\n1099511627776 0 0\n1 2 3\n", "lying count"},
      {"overflow.off", "OFF\n18446744073709551615 0 0\n1 2 3\n", "2^64"},
      {"toobig.off", "OFF\n18446744073709551616 0 0\n1 2 3\n", "not a whole number below 2^64"},
      {"truncated.off", "OFF\n3 0 0\n1 2 3\n4 5 6\n\n\n\n\n\n\n\n", "truncated: the file ends after 2 of 3 vertices"},
      {"values.off", "OFF\n1 0 0\n1 2          \n", "vertex 0 has 2 values"},
      {"noff.off", "NOFF\n1 0 0\n1 2 3 4 5 6 7\n", "vertex 0 has 7 values, a NOFF vertex has x y z nx ny nz"},
      {"variant.off", "4OFF\n1 0 0\n1 2 3 4\n", "unsupported OFF variant '4OFF'"},
      {"binary.off", "OFF BINARY\n", "binary OFF is not supported"},
      {"nokey.off", "VERTICES\n1 0 0\n1 2 3\n", "not an OFF file"},
      {"nocount.off", "OFF\n# only a comment\n", "no vertex count"},
      {"counts.off", "OFF\n1 0\n1 2 3\n", "expected the counts"},
      {"long.off", longOff, "longer than 65536 bytes"},
      {"nan.off", "OFF\n1 0 0\nnan 2 3\n", "vertex 0 has a non-finite coordinate"},
  };
  for (const auto& [file, bytes, reason] : cases) {
    SCOPED_TRACE(file);
    const std::string path = dir.file(file, bytes);
    expectFileRefused(path, reason);
    const std::string format = file.substr(file.size() - 3);
    expectBytesRefused(format, bytes, reason);
  }
  expectBytesRefused("obj", "v 1 2 3\n", "unknown point format 'obj'");
  // A zero normal in a PWN drops the normals with a note, it is no error.
  PointFileInfo info;
  EXPECT_FALSE(parseText("pwn", "1 2 3 0 0 1\n4 5 6 0 0 0\n", &info).hasNormals());
  EXPECT_TRUE(anyNoteHas(info, "normals dropped: point 1 (line 2) has a zero normal"));
  EXPECT_FALSE(parseText("off", "NOFF\n2 0 0\n1 2 3 0 0 1\n4 5 6 nan 0 0\n", &info).hasNormals());
  EXPECT_TRUE(anyNoteHas(info, "normals dropped: vertex 1 (line 4) has a non-finite normal"));
}

TEST(HostilePoints, OnlyRegularFilesAreOpenedAndNothingBlocks) {
  TempFolder dir("points_special");
  const std::string fifo = dir.path("pipe.ply"), bareFifo = dir.path("pipe");
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  ASSERT_EQ(::mkfifo(bareFifo.c_str(), 0600), 0);
  // Each call runs aside so that a reader that blocks fails the test instead of hanging it.
  auto promptly = [](const std::string& path, auto call) {
    auto pending = std::async(std::launch::async, call);
    if (pending.wait_for(std::chrono::seconds(10)) != std::future_status::ready) {
      ADD_FAILURE() << path << ": still blocked after 10 s";
      const int fd = ::open(path.c_str(), O_WRONLY | O_NONBLOCK);  // lets a reader blocked in open() go
      if (fd >= 0) ::close(fd);
    }
    pending.get();
  };
  promptly(fifo, [&] { expectFileRefused(fifo, "not a regular file (a FIFO)"); });
  promptly(fifo, [&] { expectRefusal([&] { (void)inspectPoints(fifo, {}); }, fifo, "not a regular file (a FIFO)"); });
  promptly(bareFifo, [&] { EXPECT_FALSE(isPointInput(bareFifo)); });
  promptly("/dev/zero", [&] { expectFileRefused("/dev/zero", "not a regular file (a character device)"); });
  promptly("/dev/zero", [&] { EXPECT_FALSE(isPointInput("/dev/zero")); });

  const std::string folder = dir.path("folder.ply");
  std::filesystem::create_directories(folder);
  expectFileRefused(folder, "not a regular file (a directory)");

  const std::string socketPath = dir.path("sock.xyz");
  const int s = ::socket(AF_UNIX, SOCK_STREAM, 0);
  ASSERT_GE(s, 0);
  sockaddr_un address{};
  address.sun_family = AF_UNIX;
  ASSERT_LT(socketPath.size(), sizeof address.sun_path);
  std::strcpy(address.sun_path, socketPath.c_str());
  ASSERT_EQ(::bind(s, reinterpret_cast<sockaddr*>(&address), sizeof address), 0);
  expectFileRefused(socketPath, "not a regular file (a socket)");
  ::close(s);

  expectFileRefused(dir.path("missing.ply"), "no such file");
  expectFileRefused(dir.file("notes.txt", "hello\n"), "not a point file");
}
