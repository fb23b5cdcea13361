#include <gtest/gtest.h>
#include <zlib.h>

#include <cstring>
#include <filesystem>
#include <fstream>

#include "core/shapes.h"
#include "test_support.h"
#include "volumes/load.h"

using namespace isopoint;
namespace fs = std::filesystem;

namespace {

class TempDir {
 public:
  TempDir() {
    path_ = fs::temp_directory_path() / ("isopoint_volumes_" + std::to_string(::getpid()) + "_" +
                                         ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(path_);
  }
  ~TempDir() { fs::remove_all(path_); }
  std::string file(const std::string& name, const std::string& bytes) const {
    std::string p = (path_ / name).string();
    std::ofstream(p, std::ios::binary).write(bytes.data(), std::streamsize(bytes.size()));
    return p;
  }
  [[nodiscard]] std::string path(const std::string& name) const { return (path_ / name).string(); }

 private:
  fs::path path_;
};

std::string u16Bytes(const std::vector<std::uint16_t>& v, bool big) {
  std::string s;
  for (std::uint16_t x : v) {
    char lo = char(x & 0xff), hi = char(x >> 8);
    s += big ? std::string{hi, lo} : std::string{lo, hi};
  }
  return s;
}

std::string expectError(const std::string& input, const LoadOptions& o = {}) {
  try {
    (void)loadVolume(input, o);
  } catch (const VolumeError& e) {
    return e.what();
  }
  ADD_FAILURE() << "no error for " << input;
  return {};
}

}  // namespace

TEST(RawReader, ReadsTypesAndByteOrders) {
  TempDir dir;
  std::vector<std::uint16_t> v = {1, 2, 300, 65535, 7, 8, 9, 10};
  LoadOptions o;
  o.dims = glm::ivec3(2, 2, 2);
  o.type = "u16";
  o.endian = "big";
  o.spacing = glm::dvec3(0.5, 0.5, 2.0);
  Grid g = loadVolume(dir.file("a.raw", u16Bytes(v, true)), o);
  EXPECT_EQ(g.dims, glm::ivec3(2, 2, 2));
  EXPECT_FLOAT_EQ(g.at(0, 1, 0), 300.0f);
  EXPECT_FLOAT_EQ(g.at(1, 1, 0), 65535.0f);
  EXPECT_EQ(g.spacing, glm::dvec3(0.5, 0.5, 2.0));
  o.type = "i16";
  o.endian = "little";
  Grid s = loadVolume(dir.file("b.raw", u16Bytes(v, false)), o);
  EXPECT_FLOAT_EQ(s.at(1, 1, 0), -1.0f);
  o.type = "f32";
  float f[8] = {0.5f, -2.0f, 0, 0, 0, 0, 0, 3.25f};
  Grid fl = loadVolume(dir.file("c.raw", std::string(reinterpret_cast<char*>(f), sizeof f)), o);
  EXPECT_FLOAT_EQ(fl.at(1, 0, 0), -2.0f);
  EXPECT_FLOAT_EQ(fl.at(1, 1, 1), 3.25f);
}

TEST(RawReader, BadInputNamesTheFileAndTheReason) {
  TempDir dir;
  LoadOptions o;
  o.dims = glm::ivec3(4, 4, 4);
  o.type = "u8";
  std::string truncated = dir.file("t.raw", std::string(63, 'x'));
  std::string msg = expectError(truncated, o);
  EXPECT_NE(msg.find(truncated), std::string::npos);
  EXPECT_NE(msg.find("truncated"), std::string::npos);
  msg = expectError(dir.file("big.raw", std::string(65, 'x')), o);
  EXPECT_NE(msg.find("do not match"), std::string::npos);
  o.type = "u12";
  msg = expectError(dir.file("u.raw", std::string(64, 'x')), o);
  EXPECT_NE(msg.find("unknown voxel type"), std::string::npos);
  msg = expectError(dir.path("missing.raw"), o);
  EXPECT_NE(msg.find("no such file"), std::string::npos);
  msg = expectError(dir.file("nodims.raw", std::string(64, 'x')));
  EXPECT_NE(msg.find("--dims"), std::string::npos);
}

TEST(NrrdReader, AttachedRawAndGzipWithSpacing) {
  TempDir dir;
  std::vector<std::uint16_t> v(3 * 2 * 2);
  for (std::size_t i = 0; i < v.size(); ++i) v[i] = std::uint16_t(100 * i);
  std::string header =
      "NRRD0004\n# comment\ntype: unsigned short\ndimension: 3\nsizes: 3 2 2\nendian: big\nencoding: raw\n"
      "space directions: (0.5,0,0) (0,0.5,0) (0,0,2)\nspace origin: (1,2,3)\n\n";
  Grid g = loadVolume(dir.file("a.nrrd", header + u16Bytes(v, true)), {});
  EXPECT_EQ(g.dims, glm::ivec3(3, 2, 2));
  EXPECT_FLOAT_EQ(g.at(2, 1, 1), 1100.0f);
  EXPECT_EQ(g.spacing, glm::dvec3(0.5, 0.5, 2.0));
  EXPECT_EQ(g.origin, glm::dvec3(1, 2, 3));

  std::string raw = u16Bytes(v, false);
  uLongf len = compressBound(uLong(raw.size()));
  std::string packed(len, '\0');
  ASSERT_EQ(compress(reinterpret_cast<Bytef*>(packed.data()), &len, reinterpret_cast<const Bytef*>(raw.data()), uLong(raw.size())), Z_OK);
  packed.resize(len);
  std::string gzHeader = "NRRD0004\ntype: ushort\ndimension: 3\nsizes: 3 2 2\nendian: little\nencoding: gzip\nspacings: 1 1 3\n\n";
  Grid z = loadVolume(dir.file("z.nrrd", gzHeader + packed), {});
  EXPECT_FLOAT_EQ(z.at(2, 1, 1), 1100.0f);
  EXPECT_EQ(z.spacing, glm::dvec3(1, 1, 3));
  std::string corrupt = dir.file("bad.nrrd", gzHeader + packed.substr(0, packed.size() / 2));
  EXPECT_NE(expectError(corrupt).find("gzip"), std::string::npos);
}

TEST(NrrdReader, DetachedHeaderWithAFileSeries) {
  TempDir dir;
  for (int k = 1; k <= 3; ++k) dir.file("slice." + std::to_string(k), std::string(4, char(10 * k)));
  Grid g = loadVolume(dir.file("s.nhdr", "NRRD0004\ntype: uchar\ndimension: 3\nsizes: 2 2 3\ndata file: slice.%d 1 3 1\n"), {});
  EXPECT_FLOAT_EQ(g.at(0, 0, 0), 10.0f);
  EXPECT_FLOAT_EQ(g.at(1, 1, 2), 30.0f);
  std::string missing = dir.file("m.nhdr", "NRRD0004\ntype: uchar\ndimension: 3\nsizes: 2 2 4\ndata file: slice.%d 1 4 1\n");
  EXPECT_NE(expectError(missing).find("slice.4"), std::string::npos);
}

TEST(NrrdReader, MalformedHeadersAreErrors) {
  TempDir dir;
  EXPECT_NE(expectError(dir.file("a.nrrd", "PNG\n")).find("NRRD000"), std::string::npos);
  EXPECT_NE(expectError(dir.file("b.nrrd", "NRRD0004\ntype: uchar\ndimension: 3\n\n")).find("sizes"), std::string::npos);
  EXPECT_NE(expectError(dir.file("c.nrrd", "NRRD0004\ntype: quaternion\ndimension: 3\nsizes: 1 1 1\n\n")).find("type"),
            std::string::npos);
  EXPECT_NE(expectError(dir.file("d.nrrd", "NRRD0004\ntype: uchar\ndimension: 3\nsizes: 2 x 2\n\n")).find("bad number"),
            std::string::npos);
  EXPECT_NE(expectError(dir.file("e.nrrd", "NRRD0004\ntype: uchar\ndimension: 3\nsizes: 2 2 2\n\nabc")).find("truncated"),
            std::string::npos);
  EXPECT_NE(expectError(dir.file("f.nrrd", "NRRD0004\ntype: short\ndimension: 3\nsizes: 1 1 1\n\nab")).find("endian"),
            std::string::npos);
}

TEST(Synthetic, SpecsCarryTheirTruthAndRejectUnknownKeys) {
  Grid s = makeSynthetic("synthetic:sphere,n=32,radius=10");
  ASSERT_TRUE(s.truth);
  EXPECT_EQ(s.dims, glm::ivec3(32));
  EXPECT_NEAR(s.truth->distance(glm::dvec3(15.5 + 10, 15.5, 15.5)), 0.0, 1e-12);
  EXPECT_NEAR(s.trilinear(glm::dvec3(15.5 + 10, 15.5, 15.5)), 0.5, 0.01);
  Grid t = makeSynthetic("synthetic:torus,n=40,noise=0.1,seed=3");
  EXPECT_TRUE(t.truth);
  EXPECT_LT(finiteRange(t.values).first, -0.2);  // noise pushed values below 0
  Grid ml = makeSynthetic("synthetic:ml");
  EXPECT_EQ(ml.dims, glm::ivec3(41));
  Grid ph = makeSynthetic("synthetic:phantom,n=32");
  EXPECT_FALSE(ph.truth);
  ASSERT_TRUE(ph.suggestedIso);
  EXPECT_NE(expectError("synthetic:sphere,colour=3").find("unknown key 'colour'"), std::string::npos);
  EXPECT_NE(expectError("synthetic:pyramid").find("unknown synthetic shape"), std::string::npos);
  EXPECT_NE(expectError("synthetic:sphere,n=abc").find("not a number"), std::string::npos);
}

TEST(SharedData, ToothIsBigEndianU16Ct) {
  std::string data = test::dataDir();
  if (data.empty()) GTEST_SKIP() << "../shared/data is absent (set ISOPOINT_DATA)";
  Grid g = loadVolume(data + "/volumes/tooth/tooth.nhdr", {});
  EXPECT_EQ(g.dims, glm::ivec3(103, 94, 161));
  auto [lo, hi] = finiteRange(g.values);
  EXPECT_EQ(lo, 0.0);
  EXPECT_EQ(hi, 1300.0);  // read as little-endian the maximum would be nonsense
  double mean = 0;
  for (float v : g.values) mean += v;
  EXPECT_NEAR(mean / g.values.size(), 526.9, 0.1);
}

TEST(SharedData, HeadsqIsADetachedSeriesOf93Files) {
  std::string data = test::dataDir();
  if (data.empty()) GTEST_SKIP() << "../shared/data is absent (set ISOPOINT_DATA)";
  Grid g = loadVolume(data + "/volumes/headsq/quarter.nhdr", {});
  EXPECT_EQ(g.dims, glm::ivec3(64, 64, 93));
  EXPECT_NEAR(g.spacing.x, 3.2, 1e-9);
  EXPECT_NEAR(g.spacing.z, 1.5, 1e-9);
  auto [lo, hi] = finiteRange(g.values);
  EXPECT_EQ(lo, 0.0);
  EXPECT_EQ(hi, 3926.0);
}

TEST(SharedData, BuckyIsRaw32CubedU8) {
  std::string data = test::dataDir();
  if (data.empty()) GTEST_SKIP() << "../shared/data is absent (set ISOPOINT_DATA)";
  LoadOptions o;
  o.dims = glm::ivec3(32);
  o.type = "u8";
  Grid g = loadVolume(data + "/volumes/bucky/Bucky.raw", o);
  double mean = 0;
  for (float v : g.values) mean += v;
  EXPECT_NEAR(mean / g.values.size(), 35.85, 0.01);
}

TEST(SharedData, VdbSphereLevelSetDensifiesItsActiveBox) {
  std::string data = test::dataDir();
  if (data.empty()) GTEST_SKIP() << "../shared/data is absent (set ISOPOINT_DATA)";
  Grid g = loadVolume(data + "/vdb/sphere.vdb", {});
  EXPECT_EQ(g.dims, glm::ivec3(125));
  EXPECT_NEAR(g.spacing.x, 0.05, 1e-6);
  EXPECT_NEAR(g.origin.x, -62 * 0.05, 1e-6);
  ASSERT_TRUE(g.suggestedIso);
  EXPECT_EQ(*g.suggestedIso, 0.0);
  auto [lo, hi] = finiteRange(g.values);
  EXPECT_NEAR(lo, -0.1495, 1e-3);
  EXPECT_NEAR(hi, 0.15, 1e-3);
  LoadOptions named;
  named.gridName = "nope";
  EXPECT_NE(expectError(data + "/vdb/sphere.vdb", named).find("no float grid named 'nope'"), std::string::npos);
}
