// Formats: the same volume through every reader and writer, crop and downsample while reading,
// the memory budget, and the `info` / `convert` commands.
#include <gtest/gtest.h>

#include <fcntl.h>
#include <zlib.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>

#include "app/render_command.h"
#include "fixtures.h"
#include "volumes/load.h"
#include "volumes/writers.h"

using namespace isopoint;
using namespace isopoint::test;

namespace {

// A blob of whole-number values (so DICOM's u16 with an intercept stores it exactly) on an
// anisotropic grid off the origin, in patient (RAS) space.
Grid referenceGrid() {
  Grid g;
  g.dims = {24, 20, 16};
  g.spacing = {0.5, 0.75, 1.25};
  g.origin = {-10.5, 20.25, 3.0};
  g.space = "RAS";
  g.values.resize(g.voxelCount());
  const glm::dvec3 c = g.origin + 0.5 * glm::dvec3(g.dims - 1) * g.spacing + glm::dvec3(0.3, -0.2, 0.1);
  for (int k = 0; k < g.dims.z; ++k)
    for (int j = 0; j < g.dims.y; ++j)
      for (int i = 0; i < g.dims.x; ++i) {
        const glm::dvec3 d = g.world(glm::dvec3(i, j, k)) - c;
        g.values[g.index(i, j, k)] = float(std::round(1000.0 * std::exp(-glm::dot(d, d) / 18.0)) - 300.0);
      }
  auto [lo, hi] = finiteRange(g.values);
  g.nominalMin = lo;
  g.nominalMax = hi;
  return g;
}

void expectSameGrid(const Grid& a, const Grid& b, const std::string& what) {
  ASSERT_EQ(a.dims, b.dims) << what;
  for (int c = 0; c < 3; ++c) {
    EXPECT_NEAR(a.spacing[c], b.spacing[c], 1e-9) << what;
    EXPECT_NEAR(a.origin[c], b.origin[c], 1e-9) << what;
    for (int r = 0; r < 3; ++r) EXPECT_NEAR(a.directions[c][r], b.directions[c][r], 1e-6) << what;
  }
  ASSERT_EQ(a.values.size(), b.values.size()) << what;
  std::size_t differ = 0;
  for (std::size_t i = 0; i < a.values.size(); ++i) differ += a.values[i] != b.values[i];
  EXPECT_EQ(differ, 0u) << what;
}

std::vector<std::uint8_t> renderOf(const Grid& g) {
  RenderSettings s;
  s.iso = 200.0;
  s.width = s.height = 64;
  return renderGrid(g, s).rgba;
}

long peakRssKiB() {
  std::ifstream in("/proc/self/status");
  std::string line;
  while (std::getline(in, line))
    if (line.rfind("VmHWM:", 0) == 0) return std::stol(line.substr(6));
  return -1;
}

}  // namespace

TEST(Formats, FiveFormatsGiveIdenticalGridsAndAnIdenticalRender) {
  TempFolder dir("formats_five");
  const Grid ref = referenceGrid();
  writeVolume(ref, dir.path("v.nrrd"));
  writeVolume(ref, dir.path("v.nii.gz"));
  writeVolume(ref, dir.path("v.vdb"));
  writeMetaImageFixture(ref, dir.path("v.mha"));
  writeDicomSeriesFixture(ref, dir.path("dicom"), -1024.0);
  const std::vector<std::uint8_t> image = renderOf(ref);
  std::size_t lit = 0;
  for (std::size_t i = 0; i < image.size(); i += 4) lit += image[i] > 0 || image[i + 1] > 0 || image[i + 2] > 0;
  EXPECT_GT(lit, 300u) << "the reference render shows the blob";
  for (const std::string name : {"v.nrrd", "v.nii.gz", "v.vdb", "v.mha", "dicom"}) {
    const Grid g = loadVolume(dir.path(name), {});
    expectSameGrid(ref, g, name);
    EXPECT_EQ(g.space, "RAS") << name;
    EXPECT_TRUE(renderOf(g) == image) << name << ": the render differs from the reference grid's";
  }
}

TEST(Formats, DicomSeriesIsSortedByPositionAndItsProblemsAreNamed) {
  TempFolder dir("formats_dicom");
  Grid ref = referenceGrid();
  writeDicomSeriesFixture(ref, dir.path("s"), -1024.0);
  OpenedVolume v = openVolume(dir.path("s"), {});
  EXPECT_EQ(v.header.format, "DICOM");
  EXPECT_NEAR(v.header.spacing.z, 1.25, 1e-9);
  EXPECT_EQ(v.header.intercept, -1024.0);
  // a slice missing from the middle: the spacing is no longer uniform
  std::filesystem::remove(dir.path("s/IM0008.dcm"));
  std::string msg;
  try {
    (void)loadVolume(dir.path("s"), {});
  } catch (const VolumeError& e) {
    msg = e.what();
  }
  EXPECT_NE(msg.find("not uniform"), std::string::npos) << msg;
  // a second series in the same folder: refused with a list, chosen with --series
  Grid other = ref;
  other.dims.z = 3;
  other.values.resize(other.voxelCount());
  writeDicomSeriesFixture(other, dir.path("two"), -1024.0);
  writeDicomSeriesFixture(ref, dir.path("two/second"), -1024.0);
  for (const auto& e : std::filesystem::directory_iterator(dir.path("two/second")))
    std::filesystem::rename(e.path(), dir.path("two/b_" + e.path().filename().string()));
  std::filesystem::remove(dir.path("two/second"));
  msg.clear();
  try {
    (void)loadVolume(dir.path("two"), {});
  } catch (const VolumeError& e) {
    msg = e.what();
  }
  EXPECT_NE(msg.find("2 DICOM series"), std::string::npos) << msg;
  EXPECT_NE(msg.find("--series"), std::string::npos) << msg;
}

TEST(Formats, CropAndDownsampleWhileReadingEveryFormat) {
  TempFolder dir("formats_crop");
  const Grid ref = referenceGrid();
  writeVolume(ref, dir.path("v.nrrd"), {true, "density"});
  writeVolume(ref, dir.path("v.nii"));
  writeVolume(ref, dir.path("v.vdb"));
  writeMetaImageFixture(ref, dir.path("v.mha"));
  writeDicomSeriesFixture(ref, dir.path("dicom"), -1024.0);
  const VoxelBox box{{3, 2, 4}, {15, 19, 11}};
  for (const std::string name : {"v.nrrd", "v.nii", "v.vdb", "v.mha", "dicom", "synthetic"}) {
    const std::string input = name == "synthetic" ? "synthetic:sphere,n=24,sx=0.5" : dir.path(name);
    const Grid full = loadVolume(input, {});
    LoadOptions crop;
    crop.sampling.crop = box;
    const Grid c = loadVolume(input, crop);
    ASSERT_EQ(c.dims, box.hi - box.lo) << name;
    for (int a = 0; a < 3; ++a) EXPECT_NEAR(c.origin[a], full.origin[a] + box.lo[a] * full.spacing[a], 1e-9) << name;
    for (int k = 0; k < c.dims.z; ++k)
      for (int j = 0; j < c.dims.y; ++j)
        for (int i = 0; i < c.dims.x; ++i)
          ASSERT_EQ(c.at(i, j, k), full.at(i + box.lo.x, j + box.lo.y, k + box.lo.z)) << name;
    LoadOptions down;
    down.sampling.downsample = 3;  // 24x20x16 -> 8x7x6
    const Grid d = loadVolume(input, down);
    ASSERT_EQ(d.dims, (full.dims + 2) / 3) << name;  // the last blocks partial
    for (int a = 0; a < 3; ++a) {
      EXPECT_NEAR(d.spacing[a], 3 * full.spacing[a], 1e-9);
      EXPECT_NEAR(d.origin[a], full.origin[a] + full.spacing[a], 1e-9) << "the centre of the first 3x3x3 block";
    }
    for (glm::ivec3 o : {glm::ivec3(0, 0, 0), glm::ivec3(4, 3, 2), d.dims - 1}) {
      double sum = 0;
      int n = 0;
      for (int k = 3 * o.z; k < std::min(3 * o.z + 3, full.dims.z); ++k)
        for (int j = 3 * o.y; j < std::min(3 * o.y + 3, full.dims.y); ++j)
          for (int i = 3 * o.x; i < std::min(3 * o.x + 3, full.dims.x); ++i) sum += full.at(i, j, k), ++n;
      EXPECT_NEAR(d.at(o.x, o.y, o.z), sum / n, 1e-3 * (1 + std::abs(sum / n))) << name << " block " << o.x << o.y << o.z;
    }
  }
  LoadOptions outside;
  outside.sampling.crop = VoxelBox{{0, 0, 0}, {25, 20, 16}};
  EXPECT_THROW((void)loadVolume(dir.path("v.nrrd"), outside), VolumeError);
}

TEST(Formats, SlicesPastTheCropAreNotRead) {
  // A gzip NRRD cut off in its second half: the whole volume is truncated, a crop of the first
  // slices still loads, because reading stops at the crop's last slice.
  TempFolder dir("formats_past");
  const Grid ref = referenceGrid();
  writeVolume(ref, dir.path("v.nrrd"), {true, "density"});
  std::ifstream in(dir.path("v.nrrd"), std::ios::binary);
  std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const std::string cut = dir.file("cut.nrrd", bytes.substr(0, bytes.size() * 3 / 4));
  EXPECT_THROW((void)loadVolume(cut, {}), VolumeError);
  LoadOptions first;
  first.sampling.crop = VoxelBox{{0, 0, 0}, {24, 20, 4}};
  const Grid g = loadVolume(cut, first);
  ASSERT_EQ(g.dims, glm::ivec3(24, 20, 4));
  for (int k = 0; k < 4; ++k)
    for (int j = 0; j < 20; ++j)
      for (int i = 0; i < 24; ++i) ASSERT_EQ(g.at(i, j, k), ref.at(i, j, k)) << i << "," << j << "," << k;
}

TEST(Formats, MemoryBudgetRefusesBeforeReadingAndADownsampleFits) {
  TempFolder dir("formats_budget");
  // 512^3 u8 = 128 MiB, sparse on disk (no blocks written).
  const std::string big = dir.path("big.raw");
  {
    int fd = ::open(big.c_str(), O_CREAT | O_WRONLY | O_TRUNC, 0644);
    ASSERT_GE(fd, 0);
    ASSERT_EQ(::ftruncate(fd, off_t(1) << 27), 0);
    ::close(fd);
  }
  LoadOptions o;
  o.dims = glm::ivec3(512);
  o.type = "u8";
  o.maxMemory = std::uint64_t(32) << 20;  // the grid alone would be 512 MiB of floats
  std::string msg;
  try {
    (void)loadVolume(big, o);
  } catch (const VolumeError& e) {
    msg = e.what();
  }
  EXPECT_NE(msg.find(big), std::string::npos) << msg;
  EXPECT_NE(msg.find("memory budget of 32.0 MiB"), std::string::npos) << msg;
  EXPECT_NE(msg.find("--downsample 4"), std::string::npos) << msg;
  EXPECT_NE(msg.find("--crop"), std::string::npos) << msg;
  // The 128 MiB file is streamed through, never held: the peak grows by far less than its size.
  const long before = peakRssKiB();
  o.sampling.downsample = 8;
  const Grid g = loadVolume(big, o);
  const long after = peakRssKiB();
  EXPECT_EQ(g.dims, glm::ivec3(64));
  EXPECT_EQ(std::count(g.values.begin(), g.values.end(), 0.0f), 64 * 64 * 64) << "the sparse file holds only zeros";
  EXPECT_LT(after - before, 48 * 1024) << "peak resident memory grew by " << (after - before) / 1024 << " MiB";
  // The synthetic generator is budgeted on its spec, before it generates.
  LoadOptions tiny;
  tiny.maxMemory = 1 << 20;
  EXPECT_THROW((void)loadVolume("synthetic:sphere,n=256", tiny), VolumeError);
  EXPECT_EQ(parseMemorySize("512M"), std::uint64_t(512) << 20);
  EXPECT_EQ(parseMemorySize("4G"), std::uint64_t(4) << 30);
  EXPECT_EQ(parseMemorySize("1.5GiB"), std::uint64_t(3) << 29);
  EXPECT_EQ(parseMemorySize("4096"), 4096u);
  EXPECT_THROW((void)parseMemorySize("lots"), std::invalid_argument);
  EXPECT_THROW((void)parseMemorySize("-1G"), std::invalid_argument);
  EXPECT_THROW((void)parseMemorySize("4Q"), std::invalid_argument);
}

TEST(Formats, WritersKeepObliqueOrientationAndUseNifti2ForLongAxes) {
  TempFolder dir("formats_writers");
  Grid g = referenceGrid();
  const double a = 0.5235987755982988;  // 30 degrees about z, then the k axis flipped (a left-handed grid)
  g.directions = glm::dmat3(glm::dvec3(std::cos(a), std::sin(a), 0), glm::dvec3(-std::sin(a), std::cos(a), 0), glm::dvec3(0, 0, -1));
  for (const std::string name : {"o.nrrd", "o.nii", "o.vdb"}) {
    writeVolume(g, dir.path(name));
    const Grid back = loadVolume(dir.path(name), {});
    ASSERT_EQ(back.dims, g.dims) << name;
    for (int c = 0; c < 3; ++c) {
      EXPECT_NEAR(back.origin[c], g.origin[c], 1e-5) << name;
      EXPECT_NEAR(back.spacing[c], g.spacing[c], 1e-5) << name;
      for (int r = 0; r < 3; ++r) EXPECT_NEAR(back.directions[c][r], g.directions[c][r], 1e-5) << name;
    }
    EXPECT_EQ(back.values, g.values) << name;
  }
  Grid line;
  line.dims = {33000, 2, 1};
  line.spacing = {0.1, 0.2, 0.3};
  line.origin = {1.0 / 3.0, 0, 0};
  line.values.resize(line.voxelCount());
  for (std::size_t i = 0; i < line.values.size(); ++i) line.values[i] = float(i % 1000);
  writeVolume(line, dir.path("line.nii"));
  OpenedVolume v = openVolume(dir.path("line.nii"), {});
  EXPECT_EQ(v.header.format, "NIfTI-2");
  const Grid back = loadVolume(dir.path("line.nii"), {});
  EXPECT_EQ(back.dims, line.dims);
  EXPECT_EQ(back.origin.x, 1.0 / 3.0) << "NIfTI-2 keeps doubles";
  EXPECT_EQ(back.values, line.values);
}

TEST(Formats, VdbValueTypesAreReadOrRefusedClearly) {
  TempFolder dir("formats_vdb");
  for (const std::string t : {"double", "int32", "half", "fog"}) {
    writeVdbFixture(dir.path(t + ".vdb"), t);
    const Grid g = loadVolume(dir.path(t + ".vdb"), {});
    EXPECT_EQ(g.dims, glm::ivec3(6, 5, 4)) << t;
    // The fixture fills its whole active box with one value.
    const float want = t == "double" ? 2.5f : t == "int32" ? 7.0f : t == "half" ? 0.375f : 0.5f;
    EXPECT_EQ(std::count(g.values.begin(), g.values.end(), want), 6 * 5 * 4) << t;
  }
  writeVdbFixture(dir.path("ls.vdb"), "levelset");
  const Grid ls = loadVolume(dir.path("ls.vdb"), {});
  ASSERT_TRUE(ls.suggestedIso);
  EXPECT_EQ(*ls.suggestedIso, 0.0);
  // OpenVDB's createLevelSetSphere(radius 4, centre 0, voxel 0.5): signed distance in the band
  // (half width 3 voxels), negative inside.
  EXPECT_NEAR(ls.spacing.x, 0.5, 1e-9);
  std::size_t band = 0;
  double worst = 0;
  for (int k = 0; k < ls.dims.z; ++k)
    for (int j = 0; j < ls.dims.y; ++j)
      for (int i = 0; i < ls.dims.x; ++i) {
        const double d = glm::length(ls.world(glm::dvec3(i, j, k))) - 4.0;
        if (std::abs(d) > 1.0) continue;
        ++band;
        worst = std::max(worst, std::abs(ls.at(i, j, k) - d));
      }
  EXPECT_GT(band, 500u);
  EXPECT_LT(worst, 0.05);
  auto refusal = [&](const std::string& t) {
    writeVdbFixture(dir.path(t + ".vdb"), t);
    try {
      (void)loadVolume(dir.path(t + ".vdb"), {});
    } catch (const VolumeError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(refusal("vec3s").find("holds no scalar grid (grids: vec3s (vec3s))"), std::string::npos) << refusal("vec3s");
  EXPECT_NE(refusal("empty").find("no active voxels"), std::string::npos) << refusal("empty");
  LoadOptions named;
  named.gridName = "vec3s";
  writeVdbFixture(dir.path("v.vdb"), "vec3s");
  std::string msg;
  try {
    (void)loadVolume(dir.path("v.vdb"), named);
  } catch (const VolumeError& e) {
    msg = e.what();
  }
  EXPECT_NE(msg.find("holds vec3s values"), std::string::npos) << msg;
}

TEST(Formats, InfoAndConvertFromTheCommandLine) {
  TempFolder dir("formats_cli");
  const std::string out = dir.path("s.nii.gz");
  CliResult r = runIsopoint("convert synthetic:sphere,n=16,sx=0.5 " + out);
  ASSERT_EQ(r.code, 0) << r.output;
  r = runIsopoint("info " + out);
  ASSERT_EQ(r.code, 0) << r.output;
  for (const char* want : {"NIfTI-1 (gzip)", "16 x 16 x 16", "0.5 x 1 x 1 mm", "histogram", "render (pss, f16 texture)", "RAS"})
    EXPECT_NE(r.output.find(want), std::string::npos) << want << "\n" << r.output;
  // 16 histogram rows whose counts add up to the voxels
  std::istringstream lines(r.output.substr(r.output.find("histogram")));
  std::string line;
  std::getline(lines, line);
  long total = 0;
  for (int b = 0; b < 16 && std::getline(lines, line); ++b) {
    std::istringstream fields(line);
    double from;
    long count;
    fields >> from >> count;
    total += count;
  }
  EXPECT_EQ(total, 16 * 16 * 16);
  // A failed convert leaves an existing output as it was, and no temporary beside it.
  std::ifstream before(out, std::ios::binary);
  const std::string original((std::istreambuf_iterator<char>(before)), std::istreambuf_iterator<char>());
  const std::string bad = dir.file("bad.nrrd", "NRRD0004\ntype: float\n");
  const std::size_t entries = dir.entries();
  r = runIsopoint("convert " + bad + " " + out);
  EXPECT_EQ(r.code, 1) << r.output;
  std::ifstream after(out, std::ios::binary);
  EXPECT_EQ(std::string((std::istreambuf_iterator<char>(after)), std::istreambuf_iterator<char>()), original);
  EXPECT_EQ(dir.entries(), entries);
  r = runIsopoint("convert " + out + " " + out);
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.output.find("never writes onto its input"), std::string::npos) << r.output;
  r = runIsopoint("convert " + out + " " + dir.path("x.png"));
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.output.find("cannot write this format"), std::string::npos) << r.output;
}

TEST(Formats, MultiMemberGzipIsReadAcrossItsMembers) {
  // A .nii.gz made of two gzip members (header, then samples), as pigz and bgzip write them.
  TempFolder dir("formats_members");
  const Grid ref = referenceGrid();
  writeVolume(ref, dir.path("plain.nii"));
  std::ifstream in(dir.path("plain.nii"), std::ios::binary);
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  auto gz = [&](const std::string& part, const std::string& name) {
    gzFile f = gzopen(dir.path(name).c_str(), "wb");
    gzwrite(f, part.data(), unsigned(part.size()));
    gzclose(f);
    std::ifstream back(dir.path(name), std::ios::binary);
    return std::string((std::istreambuf_iterator<char>(back)), std::istreambuf_iterator<char>());
  };
  const std::string two = gz(bytes.substr(0, 352), "a.gz") + gz(bytes.substr(352), "b.gz");
  const Grid g = loadVolume(dir.file("two.nii.gz", two), {});
  expectSameGrid(ref, g, "two members");
}
