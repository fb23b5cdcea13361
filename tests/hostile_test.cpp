// Inputs that must never hurt: each loader fed truncated files, lying headers, empty files and
// random bytes through `isopoint convert`. Every case must exit 1 (not a crash, not a sanitizer's
// abort), name the file and the reason, and leave no output file and no temporary behind.
#include <gtest/gtest.h>

#include <sys/resource.h>
#include <sys/stat.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <functional>
#include <iostream>
#include <map>
#include <random>
#include <thread>
#include <vector>

#include "fixtures.h"
#include "test_support.h"
#include "volumes/load.h"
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

namespace {
// A valid 8 x 6 x 4 series (0.5 x 0.5 x 2 mm) for the tests to break.
void writeSmallDicomSeries(const std::string& folder) {
  Grid g;
  g.dims = {8, 6, 4};
  g.spacing = {0.5, 0.5, 2.0};
  g.values.assign(g.voxelCount(), 100.0f);
  writeDicomSeriesFixture(g, folder, 0.0);
}
}  // namespace

TEST(Hostile, DicomFoldersThatAreNotASeries) {
  TempFolder dir("hostile_dicom");
  writeSmallDicomSeries(dir.path("series"));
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

// ---- the libraries' own parsers (OpenVDB, GDCM), isolated in a worker process ------------------

namespace {

namespace fs = std::filesystem;

// ../shared/hostile (beside the shared data), or "" when absent.
std::string hostileDir() {
  const std::string data = dataDir();
  if (data.empty()) return "";
  const fs::path dir = fs::path(data).parent_path() / "hostile";
  return fs::is_directory(dir) ? dir.string() : std::string();
}

void copyFolder(const std::string& from, const std::string& to) {
  fs::create_directories(to);
  for (const fs::directory_entry& e : fs::directory_iterator(from)) {
    const fs::path target = fs::path(to) / e.path().filename();
    fs::copy_file(e.path(), target, fs::copy_options::overwrite_existing);
    fs::permissions(target, fs::perms::owner_read | fs::perms::owner_write);
  }
}

// One kind of end a worker's failure message names.
const char* const kWorkerReasons[] = {"crashed on this file", "aborted on this file", "needed more than", "made no progress",
                                      "of CPU time", "without a result", "cannot read", "corrupt", "truncated"};

bool namesAReason(const std::string& output) {
  for (const char* r : kWorkerReasons)
    if (output.find(r) != std::string::npos) return true;
  return false;
}

// What a shared hostile file must end with: the file named, the reason, exit 1 within 30 s, the
// peak RSS of isopoint and its worker under 1.5 GB, no output and no temporary file.
void expectCleanRefusal(const TimedRun& r, const std::string& named, const std::string& reason, const std::string& what,
                        TempFolder& out, std::size_t entries) {
  EXPECT_FALSE(r.timedOut) << what;
  EXPECT_EQ(r.signal, 0) << what << ": " << r.output;
  EXPECT_EQ(r.code, 1) << what << ": " << r.output;
  EXPECT_NE(r.output.find(named + ": "), std::string::npos) << what << " does not name " << named << ": " << r.output;
  EXPECT_NE(r.output.find(reason), std::string::npos) << what << " should say '" << reason << "': " << r.output;
  EXPECT_EQ(r.output.find("Sanitizer"), std::string::npos) << what << ": " << r.output;
  EXPECT_EQ(r.output.find("runtime error"), std::string::npos) << what << ": " << r.output;
  EXPECT_LT(r.seconds, 30.0) << what;
  EXPECT_LT(r.peakKiB, 750 * 1024) << what << ": the sum of isopoint and its worker may exceed 1.5 GB";
  EXPECT_FALSE(fs::exists(out.path("out.nrrd"))) << what << " left an output";
  EXPECT_EQ(out.entries(), entries) << what << " left a temporary file";
}

}  // namespace

// Each file of ../shared/hostile that OpenVDB or GDCM parses, through info and convert. The reason
// for the files known when this was written is checked exactly; a new file must name some reason.
TEST(Hostile, SharedFilesThatCrashedTheLibraries) {
  const std::string hostile = hostileDir();
  if (hostile.empty()) GTEST_SKIP() << "../shared/hostile is absent";
  const std::map<std::string, std::string> reasons = {
      {"vdb_segv.vdb", "cannot read grid 'density'"},
      {"vdb_segv2.vdb", "cannot read grid 'density'"},
      {"vdb_abort.vdb", "cannot read grid 'density'"},
      {"dcm_assert_tag.1-002.dcm", "the DICOM reader (GDCM) aborted on this file (SIGABRT"},
      {"dcm_assert_pixlen.1-002.dcm", "the DICOM reader (GDCM) aborted on this file (SIGABRT"},
      {"dcm_hang_undefined_length.1-002.dcm", "the DICOM reader (GDCM) needed more than"},
      {"dcm_hang_pixlen.1-002.dcm", "the DICOM reader (GDCM) needed more than"},
  };
  const std::string series = dataDir() + "/volumes/dicom_mr_3slices";
  TempFolder dir("hostile_shared");
  TempFolder out("hostile_shared_out");
  std::size_t tried = 0;
  for (const fs::directory_entry& e : fs::directory_iterator(hostile)) {
    const std::string name = e.path().filename().string();
    const bool vdb = name.size() > 4 && name.compare(name.size() - 4, 4, ".vdb") == 0;
    const bool dicom = name.size() > 4 && name.compare(name.size() - 4, 4, ".dcm") == 0;
    if (!vdb && !dicom) continue;
    std::string input = e.path().string(), named = input;
    if (dicom) {  // in place of one slice of a copy of the series it was made from
      ASSERT_TRUE(fs::is_directory(series)) << series;
      const std::size_t dot = name.find('.');
      input = dir.path(name.substr(0, dot));
      copyFolder(series, input);
      named = input + "/" + name.substr(dot + 1);
      fs::copy_file(e.path(), named, fs::copy_options::overwrite_existing);
    }
    const auto reason = reasons.find(name);
    for (const std::vector<std::string>& args :
         {std::vector<std::string>{"info", input}, std::vector<std::string>{"convert", input, out.path("out.nrrd")}}) {
      const std::size_t entries = out.entries();
      const TimedRun r = runIsopointTimed(args, 60);
      const std::string what = args[0] + " " + name;
      expectCleanRefusal(r, named, reason != reasons.end() ? reason->second : "", what, out, entries);
      // A file without its own expected reason in the table must still give one of the general ones.
      EXPECT_TRUE(reason != reasons.end() || namesAReason(r.output)) << what << ": " << r.output;
      std::cout << "  " << what << ": exit " << r.code << " in " << r.seconds << " s, peak RSS " << r.peakKiB / 1024 << " MiB: "
                << r.output.substr(r.output.rfind(named + ": ")) << std::flush;
      ++tried;
    }
  }
  EXPECT_GE(tried, 2 * reasons.size());
}

// A FIFO named like a slice (or like a .vdb) is refused by name, before anything opens it.
TEST(Hostile, AFifoInPlaceOfAFileIsRefusedAtOnce) {
  TempFolder dir("hostile_fifo");
  writeSmallDicomSeries(dir.path("series"));
  const std::string fifo = dir.path("series/IM0002.dcm");
  fs::remove(fifo);
  ASSERT_EQ(mkfifo(fifo.c_str(), 0600), 0);
  ASSERT_EQ(mkfifo(dir.path("grid.vdb").c_str(), 0600), 0);
  for (const std::vector<std::string>& args :
       {std::vector<std::string>{"info", dir.path("series")}, std::vector<std::string>{"convert", dir.path("series"), dir.path("o.nrrd")},
        std::vector<std::string>{"info", dir.path("series/IM0001.dcm")}, std::vector<std::string>{"info", dir.path("grid.vdb")}}) {
    const TimedRun r = runIsopointTimed(args, 20);
    const std::string named = args[1] == dir.path("grid.vdb") ? args[1] : fifo;
    EXPECT_EQ(r.code, 1) << args[1] << ": " << r.output;
    EXPECT_NE(r.output.find(named + ": "), std::string::npos) << r.output;
    EXPECT_NE(r.output.find("not a regular file"), std::string::npos) << r.output;
    EXPECT_LT(r.seconds, 5.0) << r.output;
  }
  EXPECT_FALSE(fs::exists(dir.path("o.nrrd")));
}

namespace {

// Flips 1 to 8 bytes of `bytes` in [from, to): each byte xor a non-zero random value.
std::string mutate(std::string bytes, std::size_t from, std::size_t to, std::mt19937& rng) {
  const int flips = 1 + int(rng() % 8);
  for (int f = 0; f < flips; ++f) {
    const std::size_t at = from + rng() % (to - from);
    bytes[at] = char(std::uint8_t(bytes[at]) ^ std::uint8_t(1 + rng() % 255));
  }
  return bytes;
}

struct MutationRun {
  std::string input;
  TimedRun run;
};

// Runs `info` on `count` variants, two at a time (the machines have two cores). `prepare(i, slot)`
// writes variant i into the worker slot's files and returns the input to name.
std::vector<MutationRun> runVariants(int count, const std::function<std::string(int, int)>& prepare) {
  std::vector<MutationRun> runs(static_cast<std::size_t>(count));
  std::atomic<int> next{0};
  auto work = [&](int slot) {
    for (int i = next++; i < count; i = next++) {
      MutationRun& m = runs[std::size_t(i)];
      m.input = prepare(i, slot);
      m.run = runIsopointTimed({"info", m.input}, 30);
    }
  };
  std::thread other(work, 1);
  work(0);
  other.join();
  return runs;
}

// Every run ends within its deadline, by exit 0 or exit 1 (never by a signal), and every exit 1
// names the input. Prints how they ended.
void expectOnlyCleanEnds(const std::string& format, const std::vector<MutationRun>& runs) {
  std::map<std::string, int> ends;
  std::map<std::string, std::string> examples;  // the first message of each kind of refusal
  double slowest = 0, total = 0;
  std::size_t refused = 0;
  for (std::size_t i = 0; i < runs.size(); ++i) {
    const TimedRun& r = runs[i].run;
    const std::string what = format + " variant " + std::to_string(i);
    EXPECT_FALSE(r.timedOut) << what << ": " << r.output;
    EXPECT_EQ(r.signal, 0) << what << ": " << r.output;
    EXPECT_TRUE(r.code == 0 || r.code == 1) << what << ": exit " << r.code << ": " << r.output;
    EXPECT_TRUE(r.code != 1 || r.output.find(runs[i].input) != std::string::npos) << what << " does not name its input: " << r.output;
    refused += r.code == 1;
    EXPECT_EQ(r.output.find("Sanitizer"), std::string::npos) << what << ": " << r.output;
    slowest = std::max(slowest, r.seconds);
    total += r.seconds;
    std::string end = r.code == 0 ? "read" : "refused, other reason";
    for (const char* reason : kWorkerReasons)
      if (r.code == 1 && r.output.find(reason) != std::string::npos) {
        end = std::string("refused: ") + reason;
        break;
      }
    if (ends[end]++ == 0 && r.code == 1) {  // the message, from its input on (`info` prints the header before it)
      const std::size_t from = r.output.rfind(runs[i].input);
      const std::string message = from == std::string::npos ? r.output : r.output.substr(from);
      examples[end] = message.substr(0, message.find('\n'));
    }
  }
  // The checks on refusals above are not vacuous: byte flips all through a file break most
  // variants (measured: 6 of 12 to 114 of 120 refused), so at least a quarter must be.
  EXPECT_GE(refused * 4, runs.size()) << format << ": too few variants refused for the sweep to test the refusals";
  std::cout << "  " << format << ": " << runs.size() << " variants in " << total << " s, slowest " << slowest << " s;";
  for (const auto& [end, n] : ends) std::cout << " " << end << " " << n << ";";
  std::cout << "\n";
  for (const auto& [end, text] : examples) std::cout << "    e.g. " << end << ": " << text.substr(0, 300) << "\n";
}

// Variants per format for the sweep through the executable: $ISOPOINT_MUTATIONS, else 12 (each
// run starts isopoint, about a second on the 2-core machines; ISOPOINT_MUTATIONS=100 is a longer
// sweep). The sweep in this process, through the same worker, takes kInProcessMutations.
int mutationCount() {
  const char* env = std::getenv("ISOPOINT_MUTATIONS");
  return env && *env ? std::max(1, std::atoi(env)) : 12;
}
// (Under AddressSanitizer a fork costs far more, for its shadow memory's page tables: 40 there.)
#if defined(__SANITIZE_ADDRESS__)
constexpr int kInProcessMutations = 40;
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
constexpr int kInProcessMutations = 40;
#else
constexpr int kInProcessMutations = 120;
#endif
#else
constexpr int kInProcessMutations = 120;
#endif

// What both sweeps mutate: a VDB as `isopoint convert` writes one (a ramp with a constant block,
// which becomes tiles), and the shared 3-slice MR series when present, else a fixture series.
struct MutationSources {
  std::string vdb;                 // the good VDB's bytes
  std::string series;              // the good series folder
  std::vector<std::string> names;  // its files, sorted
};

MutationSources mutationSources(TempFolder& dir) {
  MutationSources m;
  Grid g;
  g.dims = {20, 16, 12};
  g.values.resize(g.voxelCount());
  for (int k = 0; k < 12; ++k)
    for (int j = 0; j < 16; ++j)
      for (int i = 0; i < 20; ++i) g.values[g.index(i, j, k)] = k < 8 && j < 8 && i < 8 ? 5.0f : float(i + j * k % 7);
  writeVolume(g, dir.path("good.vdb"));
  m.vdb = slurp(dir.path("good.vdb"));
  m.series = dataDir().empty() ? "" : dataDir() + "/volumes/dicom_mr_3slices";
  if (m.series.empty() || !fs::is_directory(m.series)) {
    Grid s;
    s.dims = {16, 12, 3};
    s.values.assign(s.voxelCount(), 300.0f);
    m.series = dir.path("fixture_series");
    writeDicomSeriesFixture(s, m.series, 0.0);
  }
  for (const fs::directory_entry& e : fs::directory_iterator(m.series)) m.names.push_back(e.path().filename().string());
  std::sort(m.names.begin(), m.names.end());
  return m;
}

std::vector<std::string> vdbVariants(const MutationSources& m, int count, std::mt19937& rng) {
  std::vector<std::string> out;
  for (int i = 0; i < count; ++i) out.push_back(mutate(m.vdb, 0, m.vdb.size(), rng));
  return out;
}

// One slice of the series mutated per variant, three variants in four within its first 4 KiB
// (the header; the pixel data are most of a real file). Pairs of file name and bytes.
std::vector<std::pair<std::string, std::string>> dicomVariants(const MutationSources& m, int count, std::mt19937& rng) {
  std::vector<std::pair<std::string, std::string>> out;
  for (int i = 0; i < count; ++i) {
    const std::string& name = m.names[std::size_t(i) % m.names.size()];
    const std::string bytes = slurp(m.series + "/" + name);
    const std::size_t header = std::min(bytes.size(), std::size_t(4096));
    out.emplace_back(name, mutate(bytes, 0, i % 4 == 3 ? bytes.size() : header, rng));
  }
  return out;
}

// Writes a DICOM variant into `folder`, a copy of the series with only that slice changed.
std::string writeDicomVariant(const MutationSources& m, const std::string& folder, const std::pair<std::string, std::string>& v) {
  copyFolder(m.series, folder);  // undoes the folder's previous variant
  std::ofstream(folder + "/" + v.first, std::ios::binary | std::ios::trunc).write(v.second.data(), std::streamsize(v.second.size()));
  return folder;
}

// Reads `input` in this process as `info` does (loadVolume: the framing check or the folder
// listing here, OpenVDB or GDCM in the worker), as a TimedRun: exit 0 when a whole grid came
// back, 1 with the message for a VolumeError, 2 for any other exception.
TimedRun loadInThisProcess(const std::string& input) {
  TimedRun r;
  const auto start = std::chrono::steady_clock::now();
  try {
    const Grid g = loadVolume(input, LoadOptions{});
    r.code = g.dims.x >= 1 && g.dims.y >= 1 && g.dims.z >= 1 && g.values.size() == g.voxelCount() ? 0 : 3;
    if (r.code) r.output = "an incomplete grid came back";
  } catch (const VolumeError& e) {
    r.code = 1;
    r.output = e.what();
  } catch (const std::exception& e) {
    r.code = 2;
    r.output = std::string("not a VolumeError: ") + e.what();
  }
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return r;
}

}  // namespace

// Bytes flipped all through a VDB file and through DICOM slices, `isopoint info` on each variant:
// whatever OpenVDB or GDCM make of them, isopoint ends cleanly (ISOPOINT_MUTATIONS variants of each
// format, 12 by default; the seed is fixed, so a failure names a variant that fails again).
TEST(Hostile, MutatedVdbAndDicomFilesEndCleanly) {
  TempFolder dir("hostile_mutations");
  const MutationSources m = mutationSources(dir);
  ASSERT_GE(m.names.size(), 2u);
  std::mt19937 rng(20261215);
  const int count = mutationCount();
  const std::vector<std::string> vdb = vdbVariants(m, count, rng);
  const std::vector<MutationRun> vdbRuns = runVariants(count, [&](int i, int) {
    return dir.file("vdb" + std::to_string(i) + ".vdb", vdb[std::size_t(i)]);
  });
  expectOnlyCleanEnds("VDB", vdbRuns);
  const auto dicom = dicomVariants(m, count, rng);
  const std::vector<MutationRun> dicomRuns = runVariants(count, [&](int i, int slot) {
    return writeDicomVariant(m, dir.path("dicom" + std::to_string(slot)), dicom[std::size_t(i)]);
  });
  expectOnlyCleanEnds("DICOM", dicomRuns);
  for (const std::vector<MutationRun>* runs : {&vdbRuns, &dicomRuns})
    for (const MutationRun& r : *runs) EXPECT_LT(r.run.peakKiB, 750 * 1024) << r.input << ": " << r.run.output;
}

// The same mutations, many more of them, read in this process through the same worker (no
// executable to start per variant: a fork and the read): every variant gives a whole grid or a
// VolumeError that starts with the input's name, within 30 s, and no worker's peak RSS reaches
// 750 MiB. A crash in this process's own part of a reader (the VDB framing check, the DICOM
// folder listing) fails the test by ending it.
TEST(Hostile, ManyMutatedVdbAndDicomFilesEndCleanlyThroughTheWorker) {
  TempFolder dir("hostile_mutations_in_process");
  const MutationSources m = mutationSources(dir);
  ASSERT_GE(m.names.size(), 2u);
  std::mt19937 rng(20261216);
  std::vector<MutationRun> vdbRuns, dicomRuns;
  for (const std::string& bytes : vdbVariants(m, kInProcessMutations, rng)) {
    MutationRun r{dir.file("variant.vdb", bytes), {}};
    r.run = loadInThisProcess(r.input);
    vdbRuns.push_back(r);
  }
  for (const auto& variant : dicomVariants(m, kInProcessMutations, rng)) {
    MutationRun r{writeDicomVariant(m, dir.path("series"), variant), {}};
    r.run = loadInThisProcess(r.input);
    dicomRuns.push_back(r);
  }
  for (const auto* runs : {&vdbRuns, &dicomRuns})
    for (const MutationRun& r : *runs) {
      EXPECT_LT(r.run.seconds, 30.0) << r.input << ": " << r.run.output;
      EXPECT_TRUE(r.run.code != 1 || r.run.output.rfind(r.input, 0) == 0) << "the message does not start with the input: " << r.run.output;
    }
  expectOnlyCleanEnds("VDB, in this process", vdbRuns);
  expectOnlyCleanEnds("DICOM, in this process", dicomRuns);
  rusage workers{};
  ASSERT_EQ(getrusage(RUSAGE_CHILDREN, &workers), 0);
  EXPECT_LT(workers.ru_maxrss, 750 * 1024) << "KiB, the peak RSS of the largest worker";
  // Both outcomes occur: the sweep reaches past the header checks into the libraries.
  for (const auto* runs : {&vdbRuns, &dicomRuns}) {
    EXPECT_GT(std::count_if(runs->begin(), runs->end(), [](const MutationRun& r) { return r.run.code == 0; }), 0);
    EXPECT_GT(std::count_if(runs->begin(), runs->end(), [](const MutationRun& r) { return r.run.code == 1; }), 0);
  }
}
