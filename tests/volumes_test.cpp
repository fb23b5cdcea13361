#include <gtest/gtest.h>
#include <zlib.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "core/shapes.h"
#include "test_support.h"
#include "volumes/load.h"
#include "volumes/writers.h"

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

// Each case written to a file must be refused with its path and its reason in the message.
struct RefusalCase {
  std::string name, bytes, reason;
};
void expectRefused(const TempDir& dir, const std::vector<RefusalCase>& cases) {
  for (const RefusalCase& c : cases) {
    std::string path = dir.file(c.name, c.bytes);
    std::string msg = expectError(path);
    EXPECT_NE(msg.find(path), std::string::npos) << msg;
    EXPECT_NE(msg.find(c.reason), std::string::npos) << c.name << ": " << msg;
  }
}

// ---- Minimal decoders, independent of volumes/: the shared data sets are checked voxel by voxel
// against what these read straight from the bytes (and against the figures of the data's
// MANIFEST.md, computed by its curator with python3), so that a reader that permutes axes, sorts
// slices wrongly or swaps bytes fails even where a mean or a range would not.

std::string fileBytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  EXPECT_TRUE(in) << "cannot open " << path;
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

// Every byte of a gzip file (zlib's gzread, which also reads plain files as they are).
std::string gunzipFile(const std::string& path) {
  gzFile f = gzopen(path.c_str(), "rb");
  EXPECT_TRUE(f) << "cannot open " << path;
  std::string out;
  if (!f) return out;
  char buf[1 << 16];
  int n;
  while ((n = gzread(f, buf, sizeof buf)) > 0) out.append(buf, std::size_t(n));
  EXPECT_EQ(n, 0) << "gzip error in " << path;
  gzclose(f);
  return out;
}

// A gzip stream held in memory.
std::string gunzipBytes(const std::string& packed) {
  z_stream z{};
  EXPECT_EQ(inflateInit2(&z, 16 + MAX_WBITS), Z_OK);
  z.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(packed.data()));
  z.avail_in = uInt(packed.size());
  std::string out;
  char buf[1 << 16];
  int rc;
  do {
    z.next_out = reinterpret_cast<Bytef*>(buf);
    z.avail_out = sizeof buf;
    rc = inflate(&z, Z_NO_FLUSH);
    out.append(buf, sizeof buf - z.avail_out);
  } while (rc == Z_OK);
  EXPECT_EQ(rc, Z_STREAM_END);
  inflateEnd(&z);
  return out;
}

// An unsigned or signed integer or a float of sizeof(T) bytes at `offset`, in either byte order.
template <class T>
T scalarAt(const std::string& bytes, std::size_t offset, bool big) {
  EXPECT_LE(offset + sizeof(T), bytes.size());
  unsigned char b[sizeof(T)];
  std::memcpy(b, bytes.data() + offset, sizeof(T));
  if (big) std::reverse(b, b + sizeof(T));
  T v;
  std::memcpy(&v, b, sizeof(T));
  return v;
}

template <class T>
std::vector<double> samplesOf(const std::string& bytes, std::size_t offset, std::size_t count, bool big) {
  EXPECT_GE(bytes.size(), offset + count * sizeof(T));
  std::vector<double> v(count);
  for (std::size_t i = 0; i < count && offset + (i + 1) * sizeof(T) <= bytes.size(); ++i)
    v[i] = double(scalarAt<T>(bytes, offset + i * sizeof(T), big));
  return v;
}

// The grid holds exactly these samples, x fastest, then y, then z (the files' order).
void expectSamples(const Grid& g, const std::vector<double>& want, const std::string& what) {
  ASSERT_EQ(g.values.size(), want.size()) << what;
  std::size_t differ = 0, first = want.size();
  for (std::size_t i = 0; i < want.size(); ++i)
    if (double(g.values[i]) != want[i]) {
      ++differ;
      first = std::min(first, i);
    }
  EXPECT_EQ(differ, 0u) << what << ": first at voxel " << first;
}

double meanOf(const std::vector<float>& v) {
  double sum = 0;
  for (float x : v) sum += x;
  return sum / double(v.size());
}

// A NIfTI-1 file's u8 samples, by its own header: sizeof_hdr 348 tells the byte order, dim[1..3]
// the size, datatype must be 2 (uint8), vox_offset where they start, scl_slope / scl_inter the
// scaling (a slope of 0 means none).
std::vector<double> niftiU8Samples(const std::string& bytes, glm::ivec3& dims) {
  const bool big = scalarAt<std::int32_t>(bytes, 0, false) != 348;
  EXPECT_EQ(scalarAt<std::int32_t>(bytes, 0, big), 348);
  for (int a = 0; a < 3; ++a) dims[a] = scalarAt<std::int16_t>(bytes, 42 + 2 * a, big);
  EXPECT_EQ(scalarAt<std::int16_t>(bytes, 70, big), 2);
  std::vector<double> v = samplesOf<std::uint8_t>(bytes, std::size_t(scalarAt<float>(bytes, 108, big)),
                                                  std::size_t(dims.x) * dims.y * dims.z, big);
  const double slope = scalarAt<float>(bytes, 112, big), inter = scalarAt<float>(bytes, 116, big);
  if (slope != 0)
    for (double& x : v) x = double(float(slope * x + inter));
  return v;
}

// One DICOM file in Implicit VR Little Endian (as the shared series is): the z of its
// ImagePositionPatient (0020,0032) and its 16-bit pixels (7FE0,0010), found by their tags.
struct DicomSlice {
  double z = 0;
  std::vector<double> pixels;
};
DicomSlice dicomSlice(const std::string& bytes, std::size_t pixelCount) {
  DicomSlice s;
  const std::size_t pos = bytes.find(std::string("\x20\x00\x32\x00", 4));
  const std::size_t pix = bytes.find(std::string("\xe0\x7f\x10\x00", 4));
  EXPECT_NE(pos, std::string::npos);
  EXPECT_NE(pix, std::string::npos);
  if (pos == std::string::npos || pix == std::string::npos) return s;
  const std::string text = bytes.substr(pos + 8, scalarAt<std::uint32_t>(bytes, pos + 4, false));
  s.z = std::stod(text.substr(text.rfind('\\') + 1));
  EXPECT_EQ(scalarAt<std::uint32_t>(bytes, pix + 4, false), 2 * pixelCount);
  s.pixels = samplesOf<std::uint16_t>(bytes, pix + 8, pixelCount, false);
  return s;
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
  for (std::size_t i = 0; i < v.size(); ++i) EXPECT_EQ(g.values[i], float(v[i])) << i;
  EXPECT_EQ(g.spacing, glm::dvec3(0.5, 0.5, 2.0));
  o.type = "i16";
  o.endian = "little";
  Grid s = loadVolume(dir.file("b.raw", u16Bytes(v, false)), o);
  EXPECT_FLOAT_EQ(s.at(1, 1, 0), -1.0f);
  for (std::size_t i = 0; i < v.size(); ++i) EXPECT_EQ(s.values[i], float(std::int16_t(v[i]))) << i;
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
  for (std::size_t i = 0; i < v.size(); ++i) EXPECT_EQ(g.values[i], float(v[i])) << i;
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
  for (std::size_t i = 0; i < v.size(); ++i) EXPECT_EQ(z.values[i], float(v[i])) << i;
  EXPECT_EQ(z.spacing, glm::dvec3(1, 1, 3));
  std::string corrupt = dir.file("bad.nrrd", gzHeader + packed.substr(0, packed.size() / 2));
  EXPECT_NE(expectError(corrupt).find("gzip"), std::string::npos);
}

TEST(NrrdReader, DetachedHeaderWithAFileSeries) {
  TempDir dir;
  for (int k = 1; k <= 3; ++k) dir.file("slice." + std::to_string(k), std::string(4, char(10 * k)));
  Grid g = loadVolume(dir.file("s.nhdr", "NRRD0004\ntype: uchar\ndimension: 3\nsizes: 2 2 3\ndata file: slice.%d 1 3 1\n"), {});
  ASSERT_EQ(g.dims, glm::ivec3(2, 2, 3));
  for (int k = 0; k < 3; ++k)  // slice k is the file slice.(k + 1), all of whose bytes are 10 (k + 1)
    for (int j = 0; j < 2; ++j)
      for (int i = 0; i < 2; ++i) EXPECT_EQ(g.at(i, j, k), 10.0f * (k + 1)) << i << "," << j << "," << k;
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
  EXPECT_EQ(*ph.suggestedIso, 400.0);  // README: the phantom's default iso, the skull at 400 HU
  EXPECT_NE(expectError("synthetic:sphere,colour=3").find("unknown key 'colour'"), std::string::npos);
  EXPECT_NE(expectError("synthetic:pyramid").find("unknown synthetic shape"), std::string::npos);
  EXPECT_NE(expectError("synthetic:sphere,n=abc").find("not a number"), std::string::npos);
}

TEST(SharedData, ToothIsBigEndianU16Ct) {
  std::string data = test::dataDir();
  if (data.empty()) GTEST_SKIP() << "../shared/data is absent (set ISOPOINT_DATA)";
  Grid g = loadVolume(data + "/volumes/tooth/tooth.nhdr", {});
  EXPECT_EQ(g.dims, glm::ivec3(103, 94, 161));
  // Every voxel as the detached header's data file holds it: big-endian u16, x fastest.
  expectSamples(g, samplesOf<std::uint16_t>(fileBytes(data + "/volumes/tooth/tooth.raw"), 0, 103 * 94 * 161, true), "tooth");
  // MANIFEST.md's figures: min 0, max 1300, mean 526.9.
  auto [lo, hi] = finiteRange(g.values);
  EXPECT_EQ(lo, 0.0);
  EXPECT_EQ(hi, 1300.0);  // read as little-endian the maximum would be nonsense
  EXPECT_NEAR(meanOf(g.values), 526.9, 0.05);
}

TEST(SharedData, HeadsqIsADetachedSeriesOf93Files) {
  std::string data = test::dataDir();
  if (data.empty()) GTEST_SKIP() << "../shared/data is absent (set ISOPOINT_DATA)";
  Grid g = loadVolume(data + "/volumes/headsq/quarter.nhdr", {});
  EXPECT_EQ(g.dims, glm::ivec3(64, 64, 93));
  EXPECT_NEAR(g.spacing.x, 3.2, 1e-9);
  EXPECT_NEAR(g.spacing.z, 1.5, 1e-9);
  // Slice k is the file quarter.(k + 1), in numeric order (by name, quarter.10 would come second):
  // 64 x 64 little-endian int16 each.
  std::vector<double> want;
  for (int k = 1; k <= 93; ++k) {
    const std::string bytes = fileBytes(data + "/volumes/headsq/quarter." + std::to_string(k));
    ASSERT_EQ(bytes.size(), 8192u) << k;
    const std::vector<double> slice = samplesOf<std::int16_t>(bytes, 0, 64 * 64, false);
    want.insert(want.end(), slice.begin(), slice.end());
  }
  expectSamples(g, want, "headsq");
  // MANIFEST.md's figures: min 0, max 3926, mean 507.7.
  auto [lo, hi] = finiteRange(g.values);
  EXPECT_EQ(lo, 0.0);
  EXPECT_EQ(hi, 3926.0);
  EXPECT_NEAR(meanOf(g.values), 507.7, 0.05);
}

TEST(SharedData, BuckyIsRaw32CubedU8) {
  std::string data = test::dataDir();
  if (data.empty()) GTEST_SKIP() << "../shared/data is absent (set ISOPOINT_DATA)";
  LoadOptions o;
  o.dims = glm::ivec3(32);
  o.type = "u8";
  Grid g = loadVolume(data + "/volumes/bucky/Bucky.raw", o);
  EXPECT_EQ(g.dims, glm::ivec3(32));
  expectSamples(g, samplesOf<std::uint8_t>(fileBytes(data + "/volumes/bucky/Bucky.raw"), 0, 32 * 32 * 32, false), "bucky");
  EXPECT_NEAR(meanOf(g.values), 35.85, 0.005);  // MANIFEST.md
}

TEST(SharedData, VdbSphereLevelSetDensifiesItsActiveBox) {
  std::string data = test::dataDir();
  if (data.empty()) GTEST_SKIP() << "../shared/data is absent (set ISOPOINT_DATA)";
  Grid g = loadVolume(data + "/vdb/sphere.vdb", {});
  // MANIFEST.md (vdb_print): voxel size 0.05, active bbox [-62, 62]^3, background 0.150024,
  // active values -0.1495 .. 0.1497.
  EXPECT_EQ(g.dims, glm::ivec3(125));
  EXPECT_NEAR(g.spacing.x, 0.05, 1e-6);
  for (int a = 0; a < 3; ++a) EXPECT_NEAR(g.origin[a], -62 * 0.05, 1e-6);
  ASSERT_TRUE(g.suggestedIso);
  EXPECT_EQ(*g.suggestedIso, 0.0);
  auto [lo, hi] = finiteRange(g.values);
  EXPECT_NEAR(lo, -0.1500, 1e-3);  // inside the band: the interior's -background
  EXPECT_NEAR(hi, 0.1500, 1e-3);
  // A level set of a sphere about the origin: the band's voxels give one radius R = |p| - v, and
  // every voxel of the densified box, band or not, is the signed distance clamped to the
  // background (inside -0.150024, outside +0.150024): a misplaced voxel or a wrong sign fails.
  double sum = 0;
  std::size_t band = 0;
  for (int k = 0; k < g.dims.z; ++k)
    for (int j = 0; j < g.dims.y; ++j)
      for (int i = 0; i < g.dims.x; ++i)
        if (std::abs(g.at(i, j, k)) < 0.1) sum += glm::length(g.world(glm::dvec3(i, j, k))) - g.at(i, j, k), ++band;
  ASSERT_GT(band, 100000u);
  const double R = sum / double(band);
  EXPECT_NEAR(R, 3.0, 0.01);  // the active box ends 0.1 past it, inside the 3-voxel band
  double worst = 0;
  for (int k = 0; k < g.dims.z; ++k)
    for (int j = 0; j < g.dims.y; ++j)
      for (int i = 0; i < g.dims.x; ++i) {
        const double d = glm::length(g.world(glm::dvec3(i, j, k))) - R;
        worst = std::max(worst, std::abs(g.at(i, j, k) - std::clamp(d, -0.150024, 0.150024)));
      }
  EXPECT_LT(worst, 1e-3) << "measured 6e-5 (values stored as half floats)";
  LoadOptions named;
  named.gridName = "nope";
  EXPECT_NE(expectError(data + "/vdb/sphere.vdb", named).find("has no grid named 'nope'"), std::string::npos);
}

namespace {

// A NIfTI-1 single file (n+1) of u16 samples, written field by field in either byte order.
std::string niftiBytes(glm::ivec3 dims, glm::vec3 pixdim, const std::vector<std::uint16_t>& samples, bool big,
                       float slope = 0, float inter = 0, short datatype = 512, short dim0 = 3) {
  std::string h(352, '\0');
  auto put = [&](std::size_t off, const void* v, std::size_t n) {
    std::memcpy(&h[off], v, n);
    if (big) std::reverse(h.begin() + long(off), h.begin() + long(off + n));
  };
  std::int32_t size = 348;
  put(0, &size, 4);
  short dim[8] = {dim0, short(dims.x), short(dims.y), short(dims.z), 1, 1, 1, 1};
  for (int i = 0; i < 8; ++i) put(40 + 2 * i, &dim[i], 2);
  short bitpix = 16;
  put(70, &datatype, 2);
  put(72, &bitpix, 2);
  float pd[4] = {1, pixdim.x, pixdim.y, pixdim.z};
  for (int i = 0; i < 4; ++i) put(76 + 4 * i, &pd[i], 4);
  float voxOffset = 352;
  put(108, &voxOffset, 4);
  put(112, &slope, 4);
  put(116, &inter, 4);
  short qform = 1;
  put(252, &qform, 2);
  float q[3] = {-10.5f, 20.0f, 3.25f};
  for (int i = 0; i < 3; ++i) put(268 + 4 * i, &q[i], 4);
  std::memcpy(&h[344], "n+1", 4);
  return h + u16Bytes(samples, big);
}

std::string gzipString(const std::string& bytes, const std::string& path) {
  gzFile f = gzopen(path.c_str(), "wb");
  gzwrite(f, bytes.data(), unsigned(bytes.size()));
  gzclose(f);
  return path;
}

}  // namespace

TEST(NiftiReader, BothByteOrdersGzipScalingSpacingAndOrigin) {
  TempDir dir;
  const glm::ivec3 dims(4, 3, 2);
  std::vector<std::uint16_t> samples(24);
  for (std::size_t i = 0; i < samples.size(); ++i) samples[i] = std::uint16_t(100 * i);
  const std::string le = dir.file("le.nii", niftiBytes(dims, {0.5f, 0.6f, 0.7f}, samples, false, 2.0f, -1024.0f));
  const std::string be = dir.file("be.nii", niftiBytes(dims, {0.5f, 0.6f, 0.7f}, samples, true, 2.0f, -1024.0f));
  const std::string gz = gzipString(niftiBytes(dims, {0.5f, 0.6f, 0.7f}, samples, false, 2.0f, -1024.0f), dir.path("gz.nii.gz"));
  for (const std::string& p : {le, be, gz}) {
    Grid g = loadVolume(p, {});
    ASSERT_EQ(g.dims, dims) << p;
    EXPECT_NEAR(g.spacing.x, 0.5, 1e-6);
    EXPECT_NEAR(g.spacing.z, 0.7, 1e-6);
    EXPECT_NEAR(g.origin.x, -10.5, 1e-6);
    EXPECT_NEAR(g.origin.z, 3.25, 1e-6);
    for (std::size_t i = 0; i < samples.size(); ++i) ASSERT_FLOAT_EQ(g.values[i], 2.0f * samples[i] - 1024.0f) << p << " " << i;
  }
  Grid scaled = loadVolume(le, {});
  EXPECT_FLOAT_EQ(float(scaled.nominalMin), -1024.0f);  // the range kappa and tau scale with
  EXPECT_FLOAT_EQ(float(scaled.nominalMax), 2.0f * 2300.0f - 1024.0f);
  // scl_slope 0 means no scaling.
  Grid raw = loadVolume(dir.file("noscale.nii", niftiBytes(dims, {1, 1, 1}, samples, false)), {});
  EXPECT_FLOAT_EQ(raw.values[5], 500.0f);
}

TEST(NiftiReader, LyingAndBrokenHeadersAreErrorsNamingTheFile) {
  TempDir dir;
  std::vector<std::uint16_t> samples(24, 7);
  const std::string good = niftiBytes({4, 3, 2}, {1, 1, 1}, samples, false);
  const std::vector<RefusalCase> cases = {
      {"empty.nii", "", "too short"},
      {"short.nii", good.substr(0, 200), "too short"},
      {"truncated.nii", good.substr(0, good.size() - 3), "truncated"},
      {"lying.nii", niftiBytes({400, 300, 200}, {1, 1, 1}, samples, false), "truncated"},
      {"zero.nii", niftiBytes({4, 0, 2}, {1, 1, 1}, samples, false), "must be positive"},
      {"negative.nii", niftiBytes({4, -3, 2}, {1, 1, 1}, samples, false), "must be positive"},
      {"nan.nii", niftiBytes({4, 3, 2}, {1, NAN, 1}, samples, false), "pixdim[2]"},
      {"type.nii", niftiBytes({4, 3, 2}, {1, 1, 1}, samples, false, 0, 0, 1536), "datatype 1536"},
      {"dim0.nii", niftiBytes({4, 3, 2}, {1, 1, 1}, samples, false, 0, 0, 512, 9), "dim[0]"},
      {"random.nii", std::string(1000, '\x5a'), "not a NIfTI file"},
  };
  expectRefused(dir, cases);
  std::string two = good;
  std::int32_t size2 = 540;
  std::memcpy(&two[0], &size2, 4);
  EXPECT_NE(expectError(dir.file("v2.nii", two)).find("NIfTI-2"), std::string::npos);
  // A gzip file cut in half: refused, naming the file and what went wrong.
  const std::string whole = fileBytes(gzipString(good, dir.path("t.nii.gz")));
  ASSERT_GT(whole.size(), 40u);
  const std::string cut = dir.file("cut.nii.gz", whole.substr(0, whole.size() / 2));
  const std::string msg = expectError(cut);
  EXPECT_NE(msg.find(cut), std::string::npos) << msg;
  EXPECT_TRUE(msg.find("gzip") != std::string::npos || msg.find("truncated") != std::string::npos) << msg;
}

TEST(SharedData, NiftiFuelAndBigEndianAvg152) {
  const std::string data = test::dataDir();
  if (data.empty()) GTEST_SKIP() << "../shared/data absent";
  const std::string fuelPath = data + "/volumes/fuel/fuel_crop.nii.gz";
  Grid fuel = loadVolume(fuelPath, {});
  EXPECT_EQ(fuel.dims, glm::ivec3(64, 33, 32));
  glm::ivec3 dims;
  const std::string fuelBytes = gunzipFile(fuelPath);
  EXPECT_EQ(scalarAt<std::int32_t>(fuelBytes, 0, false), 348) << "a little-endian header";
  expectSamples(fuel, niftiU8Samples(fuelBytes, dims), "fuel");
  EXPECT_EQ(dims, fuel.dims);
  EXPECT_NEAR(meanOf(fuel.values), 7.54, 0.005);  // MANIFEST.md
  const std::string avgPath = data + "/volumes/avg152T1/avg152T1_RL_nifti.nii.gz";
  Grid avg = loadVolume(avgPath, {});
  EXPECT_EQ(avg.dims, glm::ivec3(91, 109, 91));
  EXPECT_NEAR(avg.spacing.x, 2.0, 1e-9);
  const std::string avgBytes = gunzipFile(avgPath);
  EXPECT_EQ(scalarAt<std::int32_t>(avgBytes, 0, true), 348) << "a big-endian header";
  expectSamples(avg, niftiU8Samples(avgBytes, dims), "avg152T1");
  EXPECT_EQ(dims, avg.dims);
  EXPECT_NEAR(meanOf(avg.values), 82.90, 0.005);  // MANIFEST.md
}

TEST(MetaImageReader, LocalDetachedAndCompressedGiveTheSameGrid) {
  TempDir dir;
  std::vector<std::uint16_t> samples(24);
  for (std::size_t i = 0; i < samples.size(); ++i) samples[i] = std::uint16_t(37 * i);
  const std::string head = "ObjectType = Image\nNDims = 3\nDimSize = 4 3 2\nElementSpacing = 0.5 0.6 0.7\n"
                           "Offset = 1 -2 3\nElementType = MET_USHORT\n";
  const std::string payload = u16Bytes(samples, true);
  std::string local = dir.file("a.mha", head + "ElementByteOrderMSB = True\nElementDataFile = LOCAL\n" + payload);
  dir.file("b.raw", payload);
  std::string detached = dir.file("b.mhd", head + "BinaryDataByteOrderMSB = True\nElementDataFile = b.raw\n");
  uLongf zlen = compressBound(uLong(payload.size()));
  std::string z(zlen, '\0');
  ASSERT_EQ(compress(reinterpret_cast<Bytef*>(&z[0]), &zlen, reinterpret_cast<const Bytef*>(payload.data()), uLong(payload.size())), Z_OK);
  z.resize(zlen);
  std::string packed = dir.file("c.mha", head + "ElementByteOrderMSB = True\nCompressedData = True\nElementDataFile = LOCAL\n" + z);
  for (const std::string& p : {local, detached, packed}) {
    Grid g = loadVolume(p, {});
    ASSERT_EQ(g.dims, glm::ivec3(4, 3, 2)) << p;
    EXPECT_NEAR(g.spacing.y, 0.6, 1e-12);
    EXPECT_NEAR(g.origin.y, 2.0, 1e-12);  // Offset y = -2 in ITK's LPS is +2 in RAS
    EXPECT_EQ(g.space, "RAS");
    for (std::size_t i = 0; i < samples.size(); ++i) ASSERT_FLOAT_EQ(g.values[i], float(samples[i])) << p;
  }
  const std::vector<RefusalCase> cases = {
      {"trunc.mha", head + "ElementDataFile = LOCAL\n" + payload.substr(0, 40), "truncated"},
      {"nodims.mha", "NDims = 3\nElementType = MET_UCHAR\nElementDataFile = LOCAL\n", "missing DimSize"},
      {"zero.mha", "NDims = 3\nDimSize = 4 0 2\nElementType = MET_UCHAR\nElementDataFile = LOCAL\n", "DimSize"},
      {"type.mha", "NDims = 3\nDimSize = 1 1 1\nElementType = MET_LONG_LONG\nElementDataFile = LOCAL\nxxxxxxxx", "ElementType"},
      {"nan.mha", "NDims = 3\nDimSize = 1 1 1\nElementSpacing = 1 nan 1\nElementType = MET_UCHAR\nElementDataFile = LOCAL\nx", "finite"},
      {"huge.mha", "NDims = 3\nDimSize = 1000000 1000000 1000000\nElementType = MET_DOUBLE\nElementDataFile = LOCAL\n", "truncated"},
      {"empty.mha", "", "ElementDataFile"},
      {"random.mha", std::string(300, '\x01'), "'='"},
  };
  expectRefused(dir, cases);
}

TEST(SharedData, MetaImageHeadMr) {
  const std::string data = test::dataDir();
  if (data.empty()) GTEST_SKIP() << "../shared/data absent";
  Grid g = loadVolume(data + "/volumes/mri_head_small/HeadMRVolume.mhd", {});
  EXPECT_EQ(g.dims, glm::ivec3(48, 62, 42));
  EXPECT_NEAR(g.spacing.x, 4.0, 1e-9);
  expectSamples(g, samplesOf<std::uint8_t>(fileBytes(data + "/volumes/mri_head_small/HeadMRVolume.raw"), 0, 48 * 62 * 42, false),
                "HeadMRVolume");
  EXPECT_NEAR(meanOf(g.values), 24.47, 0.005);  // MANIFEST.md
}

TEST(SharedData, DicomMrSeriesSortedWithSpacingFromPositions) {
  const std::string data = test::dataDir();
  if (data.empty()) GTEST_SKIP() << "../shared/data absent";
  const std::string folder = data + "/volumes/dicom_mr_3slices";
  OpenedVolume v = openVolume(folder, {});
  EXPECT_EQ(v.header.format, "DICOM");
  EXPECT_EQ(v.header.dims, glm::ivec3(512, 512, 3));
  EXPECT_NEAR(v.header.spacing.x, 0.41015625, 1e-6);
  EXPECT_NEAR(v.header.spacing.z, 1.5, 1e-3);  // from ImagePositionPatient z = -92, -90.5, -89
  EXPECT_NEAR(v.header.origin.z, -92.0, 0.01);
  Grid g = loadVolume(folder, {});
  // Each file's pixels, read by their tags, stacked by ImagePositionPatient z (no rescale tags).
  std::vector<DicomSlice> slices;
  for (const char* f : {"1-003.dcm", "1-001.dcm", "1-002.dcm"}) slices.push_back(dicomSlice(fileBytes(folder + "/" + f), 512 * 512));
  std::sort(slices.begin(), slices.end(), [](const DicomSlice& a, const DicomSlice& b) { return a.z < b.z; });
  EXPECT_NEAR(slices[0].z, -92.0, 0.01);
  std::vector<double> want;
  for (const DicomSlice& s : slices) want.insert(want.end(), s.pixels.begin(), s.pixels.end());
  expectSamples(g, want, "DICOM series");
  // MANIFEST.md (pydicom): the slices at z = -92, -90.5, -89 range over 0-446, 0-441, 0-507.
  const double maxima[3] = {446, 441, 507};
  for (int k = 0; k < 3; ++k) {
    const auto first = g.values.begin() + long(k) * 512 * 512;
    EXPECT_EQ(*std::max_element(first, first + 512 * 512), maxima[k]) << "slice " << k;
    EXPECT_EQ(*std::min_element(first, first + 512 * 512), 0.0f) << "slice " << k;
  }
  // One file of the series names the series.
  EXPECT_EQ(loadVolume(folder + "/1-002.dcm", {}).dims, glm::ivec3(512, 512, 3));
}

TEST(SharedData, ObliqueFlairKeepsItsDirectionsThroughNifti) {
  const std::string data = test::dataDir();
  if (data.empty()) GTEST_SKIP() << "../shared/data absent";
  TempDir dir;
  const std::string path = data + "/volumes/mri_flair/FLAIR.nrrd";
  Grid g = loadVolume(path, {});
  EXPECT_EQ(g.dims, glm::ivec3(124, 160, 140));
  EXPECT_EQ(g.space, "RAS");
  // The header's own LPS vectors, read here: RAS negates x and y; each direction's length is
  // that axis' spacing.
  const std::string bytes = fileBytes(path);
  const std::size_t end = bytes.find("\n\n");
  ASSERT_NE(end, std::string::npos);
  const std::string header = bytes.substr(0, end + 1);
  auto vectorsOf = [&](const std::string& key) {
    std::vector<glm::dvec3> out;
    const std::size_t at = header.find(key);
    EXPECT_NE(at, std::string::npos) << key;
    if (at == std::string::npos) return out;
    std::string line = header.substr(at + key.size(), header.find('\n', at) - at - key.size());
    for (char& ch : line)
      if (ch == '(' || ch == ')' || ch == ',') ch = ' ';
    std::istringstream in(line);
    glm::dvec3 v;
    while (in >> v.x >> v.y >> v.z) out.push_back(v);
    return out;
  };
  const std::vector<glm::dvec3> axes = vectorsOf("space directions:"), origin = vectorsOf("space origin:");
  ASSERT_EQ(axes.size(), 3u);
  ASSERT_EQ(origin.size(), 1u);
  EXPECT_NE(header.find("space: left-posterior-superior"), std::string::npos);
  for (int c = 0; c < 3; ++c) {
    const glm::dvec3 ras(-axes[c].x, -axes[c].y, axes[c].z);
    EXPECT_NEAR(g.spacing[c], glm::length(ras), 1e-9) << c;
    for (int r = 0; r < 3; ++r) EXPECT_NEAR(g.directions[c][r], ras[r] / glm::length(ras), 1e-9) << c << "," << r;
  }
  EXPECT_NEAR(g.origin.x, -origin[0].x, 1e-9);
  EXPECT_NEAR(g.origin.y, -origin[0].y, 1e-9);
  EXPECT_NEAR(g.origin.z, origin[0].z, 1e-9);
  // The gzip payload after the blank line: 124 x 160 x 140 u8, x fastest (MANIFEST: mean 41.49).
  EXPECT_NE(header.find("encoding: gzip"), std::string::npos);
  expectSamples(g, samplesOf<std::uint8_t>(gunzipBytes(bytes.substr(end + 2)), 0, 124 * 160 * 140, false), "FLAIR");
  EXPECT_NEAR(meanOf(g.values), 41.49, 0.005);
  writeVolume(g, dir.path("flair.nii.gz"));
  Grid back = loadVolume(dir.path("flair.nii.gz"), {});
  for (int c = 0; c < 3; ++c) {
    EXPECT_NEAR(back.origin[c], g.origin[c], 1e-4);
    for (int r = 0; r < 3; ++r) EXPECT_NEAR(back.directions[c][r], g.directions[c][r], 1e-6);
  }
  EXPECT_EQ(back.values, g.values);
}

