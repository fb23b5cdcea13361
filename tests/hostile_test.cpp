// Inputs that must never hurt: each loader fed truncated files, lying headers, empty files and
// random bytes through `isopoint convert`. Every case must exit 1 (not a crash, not a sanitizer's
// abort), name the file and the reason, and leave no output file and no temporary behind.
#include <gtest/gtest.h>

#include <cstdint>
#include <cstring>
#include <fstream>
#include <random>
#include <vector>

#include "fixtures.h"
#include "volumes/writers.h"

using namespace isopoint;
using namespace isopoint::test;

namespace {

struct Case {
  std::string name;    // file (or folder) name
  std::string bytes;   // its content (folders: ignored)
  std::string reason;  // a word the message must hold
  std::string extra;   // more command-line options
};

std::string randomBytes(std::size_t n, unsigned seed) {
  std::mt19937 rng(seed);
  std::string s(n, '\0');
  for (char& c : s) c = char(rng() & 0xff);
  return s;
}

std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

// Runs every case through convert into out.nrrd and checks the contract.
void expectRefusals(TempFolder& dir, const std::vector<Case>& cases) {
  for (const Case& c : cases) {
    const std::string input = c.bytes == "<folder>" ? dir.path(c.name) : dir.file(c.name, c.bytes);
    const std::string output = dir.path("out.nrrd");
    const std::size_t entries = dir.entries();
    const CliResult r = runIsopoint("convert " + input + " " + output + " " + c.extra);
    EXPECT_EQ(r.code, 1) << c.name << ": " << r.output;
    EXPECT_NE(r.output.find(input), std::string::npos) << c.name << " is not named: " << r.output;
    EXPECT_NE(r.output.find(c.reason), std::string::npos) << c.name << " should say '" << c.reason << "': " << r.output;
    EXPECT_EQ(r.output.find("Sanitizer"), std::string::npos) << c.name << ": " << r.output;
    EXPECT_EQ(r.output.find("runtime error"), std::string::npos) << c.name << ": " << r.output;
    EXPECT_FALSE(std::filesystem::exists(output)) << c.name << " left an output";
    EXPECT_EQ(dir.entries(), entries) << c.name << " left a temporary file";
  }
}

template <class T>
void put(std::string& s, std::size_t offset, T v) {
  std::memcpy(&s[offset], &v, sizeof v);
}

}  // namespace

TEST(Hostile, NrrdHeadersThatLie) {
  TempFolder dir("hostile_nrrd");
  const std::string head = "NRRD0004\ntype: short\ndimension: 3\nendian: little\nencoding: raw\n";
  const std::string good = head + "sizes: 4 3 2\n\n" + std::string(48, '\x01');
  std::vector<Case> cases = {
      {"empty.nrrd", "", "not a NRRD file"},
      {"random.nrrd", randomBytes(4096, 1), "not a NRRD file"},
      {"truncated.nrrd", good.substr(0, good.size() - 5), "truncated"},
      {"lying.nrrd", head + "sizes: 400 300 200\n\n" + std::string(48, '\x01'), "truncated"},
      {"zero.nrrd", head + "sizes: 4 0 2\n\n", "bad size"},
      {"negative.nrrd", head + "sizes: 4 -3 2\n\n", "bad size"},
      {"overflow.nrrd", head + "sizes: 4294967296 4294967296 4294967296\n\n", "bad size"},
      {"type.nrrd", "NRRD0004\ntype: quaternion\ndimension: 3\nsizes: 1 1 1\n\n", "unsupported type"},
      {"nan.nrrd", head + "sizes: 4 3 2\nspacings: 1 nan 1\n\n" + std::string(48, '\x01'), "NaN"},
      {"nandir.nrrd", head + "sizes: 4 3 2\nspace dimension: 3\nspace directions: (1,0,0) (0,nan,0) (0,0,1)\n\n" + std::string(48, '\x01'), "not finite"},
      {"nohead.nrrd", head + "sizes: 4 3 2\n", "no blank line"},
      {"gzip.nrrd", "NRRD0004\ntype: uchar\ndimension: 3\nsizes: 4 3 2\nencoding: gzip\n\n" + randomBytes(64, 2), "gzip"},
      {"pattern.nhdr", "NRRD0004\ntype: uchar\ndimension: 3\nsizes: 4 3 2\ndata file: %s%n 1 2 1\n", "exactly one %d"},
      {"missing.nhdr", "NRRD0004\ntype: uchar\ndimension: 3\nsizes: 4 3 2\ndata file: nowhere.raw\n", "its data file 'nowhere.raw' (" },
  };
  expectRefusals(dir, cases);
}

TEST(Hostile, NiftiHeadersThatLie) {
  TempFolder dir("hostile_nifti");
  Grid g;
  g.dims = {4, 3, 2};
  g.values.assign(24, 1.0f);
  writeVolume(g, dir.path("good.nii"));
  const std::string good = slurp(dir.path("good.nii"));
  auto with = [&](auto edit) {
    std::string s = good;
    edit(s);
    return s;
  };
  // NIfTI-2 header claiming 2^40 voxels along each axis: the product overflows 64 bits.
  std::string v2(552, '\0');
  put<std::int32_t>(v2, 0, 540);
  std::memcpy(&v2[4], "n+2\0\r\n\032\n", 8);
  put<std::int16_t>(v2, 12, 16);
  put<std::int64_t>(v2, 16, 3);
  for (int a = 0; a < 3; ++a) put<std::int64_t>(v2, 24 + 8 * a, std::int64_t(1) << 40);
  for (int a = 0; a < 3; ++a) put<double>(v2, 112 + 8 * a, 1.0);
  put<std::int64_t>(v2, 168, 544);
  std::vector<Case> cases = {
      {"empty.nii", "", "too short"},
      {"random.nii", randomBytes(1000, 3), "not a NIfTI file"},
      {"header.nii", good.substr(0, 200), "too short"},
      {"truncated.nii", good.substr(0, good.size() - 3), "truncated"},
      {"lying.nii", with([](std::string& s) { put<std::int16_t>(s, 42, 400); }), "truncated"},
      {"zero.nii", with([](std::string& s) { put<std::int16_t>(s, 44, 0); }), "must be positive"},
      {"negative.nii", with([](std::string& s) { put<std::int16_t>(s, 44, -3); }), "must be positive"},
      {"overflow.nii", v2, "overflow 64 bits"},
      {"type.nii", with([](std::string& s) { put<std::int16_t>(s, 70, 1536); }), "datatype 1536"},
      {"nan.nii", with([](std::string& s) { put<float>(s, 84, NAN); }), "pixdim[2]"},
      {"offset.nii", with([](std::string& s) { put<float>(s, 108, 1e30f); }), "vox_offset"},
      {"gzip.nii.gz", std::string("\x1f\x8b\x08\x00", 4) + randomBytes(100, 4), "gzip"},
  };
  expectRefusals(dir, cases);
}

TEST(Hostile, MetaImageHeadersThatLie) {
  TempFolder dir("hostile_mha");
  const std::string head = "ObjectType = Image\nNDims = 3\nElementSpacing = 1 1 1\n";
  auto mha = [&](const std::string& dims, const std::string& type, const std::string& data, const std::string& more = "") {
    return head + more + "DimSize = " + dims + "\nElementType = " + type + "\nElementDataFile = LOCAL\n" + data;
  };
  std::vector<Case> cases = {
      {"empty.mha", "", "no ElementDataFile"},
      {"random.mha", randomBytes(3000, 5), "MetaImage"},
      {"truncated.mha", mha("4 3 2", "MET_SHORT", std::string(40, '\x01')), "truncated"},
      {"lying.mha", mha("400 300 200", "MET_SHORT", std::string(48, '\x01')), "truncated"},
      {"zero.mha", mha("4 0 2", "MET_UCHAR", ""), "DimSize"},
      {"negative.mha", mha("4 -3 2", "MET_UCHAR", ""), "DimSize"},
      {"overflow.mha", mha("4294967296 4294967296 4294967296", "MET_UCHAR", ""), "DimSize"},
      {"type.mha", mha("4 3 2", "MET_QUATERNION", ""), "ElementType"},
      {"nan.mha", "ObjectType = Image\nNDims = 3\nElementSpacing = 1 nan 1\nDimSize = 4 3 2\nElementType = MET_UCHAR\nElementDataFile = LOCAL\n" + std::string(24, '\x01'), "not a finite number"},
      {"zlib.mha", mha("4 3 2", "MET_UCHAR", randomBytes(40, 6), "CompressedData = True\n"), "corrupt"},
      {"missing.mhd", "NDims = 3\nDimSize = 4 3 2\nElementType = MET_UCHAR\nElementDataFile = gone.raw\n", "its ElementDataFile 'gone.raw' ("},
  };
  expectRefusals(dir, cases);
}

TEST(Hostile, RawFilesThatDoNotMatchTheirOptions) {
  TempFolder dir("hostile_raw");
  std::vector<Case> cases = {
      {"empty.raw", "", "truncated", "--dims 4,3,2 --type u8"},
      {"random.raw", randomBytes(100, 7), "do not match", "--dims 4,3,2 --type u8"},
      {"truncated.raw", std::string(23, '\0'), "truncated", "--dims 4,3,2 --type u8"},
      {"lying.raw", std::string(24, '\0'), "truncated", "--dims 65536,65536,65536 --type f64"},
      {"type.raw", std::string(24, '\0'), "unknown voxel type", "--dims 4,3,2 --type q7"},
      {"nodims.raw", std::string(24, '\0'), "needs --dims", "--type u8"},
      {"offset.raw", std::string(24, '\0'), "truncated", "--dims 4,3,2 --type u8 --raw-offset 18446744073709551000"},
  };
  expectRefusals(dir, cases);
  // Options that are wrong in themselves are usage errors (exit 2) naming the option.
  // Each names the option and quotes the part that is wrong.
  const std::vector<std::pair<std::string, std::string>> bad = {{"--dims 0,3,2", "'0'"},
                                                                {"--dims -4,3,2", "'-4'"},
                                                                {"--spacing 1,nan,1", "'nan'"},
                                                                {"--crop 0,0,0,0,1,1", "'0,0,0,0,1,1'"},
                                                                {"--max-memory lots", "'lots'"}};
  for (const auto& [opts, quoted] : bad) {
    const CliResult r = runIsopoint(std::string("convert ") + dir.file("x.raw", std::string(24, '\0')) + " " + dir.path("o.nrrd") +
                                    " --type u8 " + opts);
    EXPECT_EQ(r.code, 2) << opts << ": " << r.output;
    EXPECT_NE(r.output.find(opts.substr(0, opts.find(' ')) + ":"), std::string::npos) << opts << ": " << r.output;
    EXPECT_NE(r.output.find(quoted), std::string::npos) << opts << ": " << r.output;
    EXPECT_FALSE(std::filesystem::exists(dir.path("o.nrrd")));
  }
}

TEST(Hostile, VdbFilesThatAreBroken) {
  TempFolder dir("hostile_vdb");
  Grid g;
  g.dims = {8, 8, 8};
  g.values.assign(512, 1.0f);
  for (std::size_t i = 0; i < g.values.size(); ++i) g.values[i] = float(i % 17);
  writeVolume(g, dir.path("good.vdb"));
  const std::string good = slurp(dir.path("good.vdb"));
  writeVdbFixture(dir.path("vec.vdb"), "vec3s");
  writeVdbFixture(dir.path("empty_grid.vdb"), "empty");
  std::vector<Case> cases = {
      {"empty.vdb", "", "not a VDB file"},
      {"random.vdb", randomBytes(5000, 8), "not a VDB file"},
      {"flipped.vdb", [&] { std::string b = good; for (std::size_t i = 60; i < b.size(); i += 97) b[i] = char(~b[i]); return b; }(), "corrupt VDB file"},
      // The first grid's name claims 4 GiB: OpenVDB would allocate it; the framing check refuses.
      {"huge_name.vdb", [&] { std::string b = good; put<std::uint32_t>(b, 65, 0xffffff00u); return b; }(), "a name of 4294967040 bytes"},
      {"truncated.vdb", good.substr(0, good.size() / 2), "truncated"},
      {"header.vdb", good.substr(0, 40), "truncated"},
      {"vec.vdb", slurp(dir.path("vec.vdb")), "no scalar grid"},
      {"empty_grid.vdb", slurp(dir.path("empty_grid.vdb")), "no active voxels"},
      {"named.vdb", good, "has no grid named 'x'", "--grid x"},
  };
  expectRefusals(dir, cases);
}

TEST(Hostile, DicomFoldersThatAreNotASeries) {
  TempFolder dir("hostile_dicom");
  Grid g;
  g.dims = {8, 6, 4};
  g.spacing = {0.5, 0.5, 2.0};
  g.values.assign(g.voxelCount(), 100.0f);
  writeDicomSeriesFixture(g, dir.path("series"), 0.0);
  std::filesystem::create_directories(dir.path("junk"));
  dir.file("junk/a", "");
  dir.file("junk/b", randomBytes(2000, 9));
  std::filesystem::create_directories(dir.path("cut"));
  for (int k = 1; k <= 4; ++k) {
    const std::string name = "IM000" + std::to_string(k) + ".dcm";
    std::string bytes = slurp(dir.path("series/" + name));
    if (k == 3) bytes = bytes.substr(0, bytes.size() - 40);  // pixel data cut short
    dir.file("cut/" + name, bytes);
  }
  std::filesystem::create_directories(dir.path("dup"));
  for (int k = 1; k <= 4; ++k) {
    const std::string name = "IM000" + std::to_string(k) + ".dcm";
    dir.file("dup/" + name, slurp(dir.path("series/" + name)));
  }
  dir.file("dup/copy.dcm", slurp(dir.path("series/IM0002.dcm")));
  std::filesystem::create_directories(dir.path("nothing"));
  std::vector<Case> cases = {
      {"junk", "<folder>", "without DICOM images"},
      {"nothing", "<folder>", "without DICOM images"},
      {"cut", "<folder>", "truncated: the pixel data need 96 bytes"},
      {"dup", "<folder>", "same position"},
  };
  expectRefusals(dir, cases);
}
